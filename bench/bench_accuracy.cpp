// The accuracy report: error against time for every quality knob, written as
// docs/accuracy.md with SVG plots (Pareto front marked) and PNG renders.
//
//   bench_accuracy --out docs            the full run (a few minutes on 2 cores)
//   bench_accuracy --quick --out DIR     small volumes and images (CI smoke)
//
// Knobs: step, interpolation, early termination and classification on
// Marschner-Lobb; point against pre-integrated classification on the sharp
// transfer functions (examples/sphere-shells.xml, Taylor-Green at sigma 0.05),
// with the largest pre-integrated step that matches point sampling at 0.5 and
// 0.25; float16 compositing wire; JPEG quality of sample images; time blend
// against the nearest step; Marschner-Lobb against its analytic field.
// Every render goes through the public ray caster (farm/render/raycaster.h).
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <sys/utsname.h>
#include <unistd.h>

#include "bench/bench_measure.h"
#include "bench/bench_scenes.h"
#include "bench/svg_plot.h"
#include "farm/core/atomic_file.h"
#include "farm/image/image_io.h"
#include "farm/render/analytic_march.h"
#include "farm/render/frame_setup.h"
#include "farm/render/raycaster.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/samples/strip_packing.h"
#include "farm/volume/generators.h"
#include "worker/compositing/half_float.h"

using namespace farm;
using bench::psnr;
using bench::rmse;
using bench::Timed;

namespace {

struct Options {
  bool quick = false;
  int repeats = 3;
  double rowBudget = 3.0;  // seconds: stop repeating a row after this
  std::string out = ".";
};

// One measured setting of a knob: a point of a series in its plot and a row of its table.
struct Measured {
  std::string series, setting;
  double seconds;  // the cost: per frame unless the section says otherwise
  double error;    // RMSE in [0, 1] units
  std::string extra;  // a further column, or empty
};

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string psnrText(double e) { return std::isfinite(psnr(e)) ? fmt("%.2f", psnr(e)) : "exact"; }

// The report: markdown text, and the files next to it under accuracy/.
class Report {
 public:
  explicit Report(std::string outDir) : dir_(std::move(outDir)) {
    std::filesystem::create_directories(dir_ + "/accuracy");
  }
  std::ostringstream md;
  std::string file(const std::string& name) const { return dir_ + "/accuracy/" + name; }

  // A table of the rows and a plot of error against cost, the Pareto front marked in both.
  void knob(const std::string& id, const std::string& plotTitle, const std::string& costLabel,
            const std::vector<Measured>& rows, const std::string& extraHeader = "") {
    std::vector<double> cost, err;
    for (const Measured& r : rows) {
      cost.push_back(r.seconds);
      err.push_back(r.error);
    }
    std::vector<bool> onFront(rows.size(), false);
    for (size_t i : bench::paretoFront(cost, err)) onFront[i] = true;
    md << "| series | setting | " << costLabel << " | RMSE | PSNR dB |" << (extraHeader.empty() ? "" : " " + extraHeader + " |")
       << " Pareto |\n| --- | --- | --- | --- | --- |" << (extraHeader.empty() ? "" : " --- |") << " --- |\n";
    for (size_t i = 0; i < rows.size(); ++i) {
      const Measured& r = rows[i];
      md << "| " << r.series << " | " << r.setting << " | " << fmt("%.4f", r.seconds) << " | " << fmt("%.2e", r.error)
         << " | " << psnrText(r.error) << " |" << (extraHeader.empty() ? "" : " " + r.extra + " |")
         << (onFront[i] ? " ● |" : "  |") << '\n';
    }
    bench::SvgPlot plot;
    plot.title = plotTitle;
    plot.xLabel = costLabel + " (log scale)";
    plot.yLabel = "PSNR (dB) against the reference";
    for (const Measured& r : rows) {
      if (plot.series.empty() || plot.series.back().name != r.series) plot.series.push_back({r.series, {}});
      plot.series.back().points.push_back({r.seconds, psnr(r.error), r.setting});
    }
    plot.write(file(id + ".svg"));
    md << "\n![" << plotTitle << "](accuracy/" << id << ".svg)\n\n";
    std::printf("  %s: %zu rows, plot accuracy/%s.svg\n", id.c_str(), rows.size(), id.c_str());
    std::fflush(stdout);
  }

  void png(const std::string& name, const PartialImage& img, Color background) {
    writePng(file(name), toRGB8(img, background));
  }

  void write() {
    AtomicFile f(dir_ + "/accuracy.md");
    {
      std::ofstream o(f.tempPath());
      o << md.str();
      if (!o) throw std::runtime_error("cannot write " + f.tempPath());
    }
    f.commit();
  }

 private:
  std::string dir_;
};

// A scene from an example job: its volume, camera, transfer function, light
// and settings, with the quality knobs left to each row.
struct JobScene {
  JobSpec job;
  std::shared_ptr<const VolumeSource> source;
  BrickVolumePtr volume;
  Camera camera;
  FrameEffects effects;

  JobScene(JobSpec j, int resolution, int size)
      : job(std::move(j)),
        source([&] {
          job.dataset.resolution = resolution;
          return std::shared_ptr<const VolumeSource>(makeGenerator(job.dataset));
        }()),
        volume(source->loadAll(0)),
        camera(makeCamera(viewOf(job.keyframes.front()), source->info(), size, size)) {
    effects.light = job.scene.light;
  }

  RenderSettings settings(float step, Classification c, Interpolation i = Interpolation::Trilinear,
                          float termination = -1) const {
    JobSpec k = job;
    k.quality.step = step;
    k.quality.classification = c;
    k.quality.interpolation = i;
    if (termination >= 0) k.quality.earlyTermination = termination;
    return RenderSettings::fromJob(k);
  }
  // The job's transfer function baked for the settings (pre-integrated when they say so).
  TransferTable table(const RenderSettings& s) const {
    JobSpec k = job;
    k.quality.step = s.step;
    k.quality.classification = s.classification;
    return makeTransferTable(k, job.keyframes.front().ranges);
  }
  Timed time(const RenderSettings& s, const Options& o) const {
    return bench::timeRender({volume.get(), nullptr, 0}, camera, table(s), s, o.repeats, o.rowBudget, effects);
  }
  Timed reference(float step) const {
    const RenderSettings s = settings(step, Classification::Point, Interpolation::Trilinear, 1.0f);
    return bench::timeRender({volume.get(), nullptr, 0}, camera, table(s), s, 1, 0, effects);
  }
  std::string describe(const std::string& example) const {
    std::ostringstream d;
    const Keyframe& k = job.keyframes.front();
    d << "`examples/" << example << ".xml` at " << source->info().dims.x << "^3 into " << camera.width() << "x"
      << camera.height() << " (azimuth " << k.azimuth << ", zenith " << k.zenith << ", zoom " << k.zoom
      << "), shading " << (job.effects.shading == Shading::Phong ? "Phong" : "none") << ", transfer function "
      << (job.transfer.kind == TransferKind::Piecewise ? "piecewise" : fmt("Gaussian sigma %g", job.transfer.sigma));
    return d.str();
  }
};

std::string stepText(float s) { return fmt("%g", s); }

// --- step, interpolation, early termination, classification -------------------
void marschnerLobbKnobs(Report& rep, const Options& o) {
  const int res = o.quick ? 64 : 256, size = o.quick ? 128 : 512;
  const JobScene scene(bench::exampleJob("marschner-lobb"), res, size);
  const float refStep = 1.0f / 16;
  std::printf("Marschner-Lobb %d^3 -> %d^2: reference at step 1/16...\n", res, size);
  const Timed ref = scene.reference(refStep);
  auto& md = rep.md;
  md << "## Step, interpolation, early termination, classification (Marschner-Lobb)\n\n"
     << "Scene: " << scene.describe("marschner-lobb") << ". Reference: the same voxels at step 1/16 voxel, trilinear, "
     << "point classification, no early termination (" << fmt("%.2f", ref.median) << " s). "
     << "It measures the ray caster's own error, not the voxelisation's (that is the analytic section below). "
     << "Each knob is varied around the default (step 0.5, trilinear, termination 0.998, point).\n\n";

  const float steps[] = {4, 2, 1, 0.5f, 0.25f, 0.125f};
  const auto sweep = [&](const std::string& series, Classification c, Interpolation i) {
    std::vector<Measured> rows;
    for (float st : steps) {
      const Timed t = scene.time(scene.settings(st, c, i), o);
      rows.push_back({series, "step " + stepText(st), t.min, rmse(t.image, ref.image), ""});
    }
    return rows;
  };
  const std::vector<Measured> point = sweep("trilinear, point", Classification::Point, Interpolation::Trilinear);
  const std::vector<Measured> nearest = sweep("nearest, point", Classification::Point, Interpolation::Nearest);
  const std::vector<Measured> pre = sweep("trilinear, preintegrated", Classification::PreIntegrated, Interpolation::Trilinear);

  md << "### Step (trilinear, point, termination 0.998)\n\n";
  rep.knob("ml-step", "Marschner-Lobb: step", "s/frame", point);
  md << "### Interpolation\n\n";
  std::vector<Measured> interp = point;
  interp.insert(interp.end(), nearest.begin(), nearest.end());
  rep.knob("ml-interpolation", "Marschner-Lobb: trilinear against nearest", "s/frame", interp);
  md << "### Early termination (trilinear, point)\n\n";
  std::vector<Measured> term;
  for (float st : {1.0f, 0.5f})
    for (float et : {0.9f, 0.95f, 0.99f, 0.998f, 1.0f}) {
      const Timed t = scene.time(scene.settings(st, Classification::Point, Interpolation::Trilinear, et), o);
      term.push_back({"step " + stepText(st), "term " + bench::terminationName(et), t.min, rmse(t.image, ref.image), ""});
    }
  rep.knob("ml-termination", "Marschner-Lobb: early termination threshold", "s/frame", term);
  md << "### Classification\n\n";
  std::vector<Measured> cls = point;
  cls.insert(cls.end(), pre.begin(), pre.end());
  rep.knob("ml-classification", "Marschner-Lobb: point against pre-integrated", "s/frame", cls);
}

// --- pre-integration on sharp transfer functions -----------------------------
struct Matched {
  std::string scene;
  float pointStep;
  double pointSeconds, pointError;
  float preStep;  // 0: none matched
  double preSeconds, preError;
};

void sharpScene(Report& rep, const Options& o, const std::string& example, const std::string& id, JobScene scene,
                std::vector<Matched>& matched) {
  std::printf("%s: reference at step 1/16...\n", id.c_str());
  const Timed ref = scene.reference(1.0f / 16);
  // Pre-integration converges to the same integral: how far apart the two
  // classifications are at the reference step bounds the reference's own error.
  const RenderSettings preRef = scene.settings(1.0f / 16, Classification::PreIntegrated, Interpolation::Trilinear, 1.0f);
  const Timed preRefT = bench::timeRender({scene.volume.get(), nullptr, 0}, scene.camera, scene.table(preRef), preRef,
                                          1, 0, scene.effects);
  const Color bg = scene.job.image.background;
  auto& md = rep.md;
  md << "### " << id << "\n\nScene: " << scene.describe(example)
     << ". Reference: point classification at step 1/16 voxel, no early termination (" << fmt("%.2f", ref.median)
     << " s); pre-integrated at 1/16 differs from it by RMSE " << fmt("%.1e", rmse(preRefT.image, ref.image))
     << " (the reference's own uncertainty).\n\n";
  const std::vector<float> steps = {0.25f, 0.375f, 0.5f, 0.75f, 1, 1.5f, 2, 3, 4};
  std::vector<Measured> rows;
  std::vector<Timed> pointT, preT;
  for (Classification c : {Classification::Point, Classification::PreIntegrated})
    for (float st : steps) {
      Timed t = scene.time(scene.settings(st, c), o);
      rows.push_back({bench::name(c), "step " + stepText(st), t.min, rmse(t.image, ref.image), ""});
      (c == Classification::Point ? pointT : preT).push_back(std::move(t));
    }
  rep.knob(id, id + ": point against pre-integrated", "s/frame", rows);
  rep.png(id + "-reference.png", ref.image, bg);
  for (float target : {0.5f, 0.25f}) {
    const size_t pi = size_t(std::find(steps.begin(), steps.end(), target) - steps.begin());
    const Measured& p = rows[pi];
    Matched m{id, target, p.seconds, p.error, 0, 0, 0};
    for (size_t i = 0; i < steps.size(); ++i) {
      const Measured& q = rows[steps.size() + i];
      if (q.error <= p.error && steps[i] > m.preStep) m = {id, target, p.seconds, p.error, steps[i], q.seconds, q.error};
    }
    matched.push_back(m);
    rep.png(id + "-point-" + stepText(target) + ".png", pointT[pi].image, bg);
    if (m.preStep > 0) {
      const size_t qi = size_t(std::find(steps.begin(), steps.end(), m.preStep) - steps.begin());
      rep.png(id + "-preintegrated-" + stepText(m.preStep) + ".png", preT[qi].image, bg);
    }
  }
}

void preIntegration(Report& rep, const Options& o) {
  const int size = o.quick ? 128 : 512;
  auto& md = rep.md;
  md << "## Pre-integration on sharp transfer functions\n\n"
     << "Point sampling classifies each piece of a ray at its midpoint; a transfer function narrower than the value "
        "change over one step aliases (moiré, wood grain, speckle). Pre-integration (Engel, Kraus, Ertl 2001) "
        "classifies the piece from its two end values through a 2-D table of the integral. Steps from 0.25 to 4 "
        "voxels, trilinear, early termination 0.998.\n\n";
  std::vector<Matched> matched;
  sharpScene(rep, o, "sphere-shells", "shells", JobScene(bench::exampleJob("sphere-shells"), o.quick ? 64 : 192, size),
             matched);
  JobSpec tg = bench::exampleJob("taylor-green-tour");
  tg.transfer.sigma = 0.05f;
  sharpScene(rep, o, "taylor-green-tour", "taylor-green-sigma-0.05", JobScene(tg, o.quick ? 48 : 128, size), matched);

  md << "### The largest pre-integrated step at the error of point sampling\n\n"
     << "| scene | point step | point s/frame | point RMSE | largest preintegrated step with RMSE <= | its s/frame | "
        "its RMSE | time saved |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const Matched& m : matched) {
    md << "| " << m.scene << " | " << stepText(m.pointStep) << " | " << fmt("%.4f", m.pointSeconds) << " | "
       << fmt("%.2e", m.pointError) << " | ";
    if (m.preStep > 0)
      md << stepText(m.preStep) << " | " << fmt("%.4f", m.preSeconds) << " | " << fmt("%.2e", m.preError) << " | "
         << fmt("%.0f %%", 100.0 * (1.0 - m.preSeconds / m.pointSeconds)) << " |\n";
    else
      md << "none of the steps tried | | | |\n";
  }
  md << "\nImages (reference, point at 0.5 and 0.25, pre-integrated at the matching steps):\n\n";
  for (const std::string id : {"shells", "taylor-green-sigma-0.05"}) {
    md << "| " << id << " reference | point 0.5 |";
    std::string cells = "| ![](accuracy/" + id + "-reference.png) | ![](accuracy/" + id + "-point-0.5.png) |";
    for (const Matched& m : matched)
      if (m.scene == id && m.pointStep == 0.5f && m.preStep > 0) {
        md << " preintegrated " << stepText(m.preStep) << " |";
        cells += " ![](accuracy/" + id + "-preintegrated-" + stepText(m.preStep) + ".png) |";
      }
    md << " point 0.25 |";
    cells += " ![](accuracy/" + id + "-point-0.25.png) |";
    for (const Matched& m : matched)
      if (m.scene == id && m.pointStep == 0.25f && m.preStep > 0) {
        md << " preintegrated " << stepText(m.preStep) << " |";
        cells += " ![](accuracy/" + id + "-preintegrated-" + stepText(m.preStep) + ".png) |";
      }
    md << "\n|";
    for (size_t i = 0, n = size_t(std::count(cells.begin(), cells.end(), '|')) - 1; i < n; ++i) md << " --- |";
    md << "\n" << cells << "\n\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The accuracy report: error against time for every quality knob (docs/accuracy.md)"};
  Options o;
  int threads = int(tbb::info::default_concurrency());
  app.add_option("--out", o.out, "directory of accuracy.md and accuracy/*.svg, *.png");
  app.add_option("--repeats", o.repeats, "renders per row (median)")->check(CLI::Range(1, 100));
  app.add_option("--row-budget", o.rowBudget, "stop repeating a row after this many seconds");
  app.add_option("--threads", threads, "render threads")->check(CLI::Range(1, 1024));
  app.add_flag("--quick", o.quick, "small volumes and images, 1 repeat (a smoke run)");
  CLI11_PARSE(app, argc, argv);
  if (o.quick) o.repeats = 1;

  try {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    const auto t0 = std::chrono::steady_clock::now();
    Report rep(o.out);
    utsname u{};
    uname(&u);
    double load[3] = {0, 0, 0};
    getloadavg(load, 3);
    char date[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    rep.md << "# Accuracy against time\n\n"
           << "Generated by `bench_accuracy" << (o.quick ? " --quick" : "") << "` (bench/bench_accuracy.cpp) on "
           << date << ", " << u.machine << " " << u.nodename << ", " << threads << " render threads, load average "
           << fmt("%.1f", load[0]) << " at the start. Do not edit by hand: run `build/release/bench/bench_accuracy "
           << "--out docs` and commit the result.\n\n"
           << "Times are per frame, the fastest of up to " << o.repeats << " renders (fewer once a row has taken "
           << o.rowBudget << " s): the machine was shared with other work and loaded, and the fastest render is the "
           << "one least disturbed by it. Compare ratios within one run, not across runs. Error: RMSE of the final RGB over black, float, [0, 1] units, over all pixels; PSNR = 20 log10(1 / "
           << "RMSE). In every plot the grey band and the black rings mark the Pareto front: the settings that no "
           << "other setting of the same plot beats in both time and error (● in the tables).\n\n";
    marschnerLobbKnobs(rep, o);
    preIntegration(rep, o);
    rep.md << "\nWhole run: " << fmt("%.0f", bench::secondsSince(t0)) << " s.\n";
    rep.write();
    std::printf("wrote %s/accuracy.md in %.0f s\n", o.out.c_str(), bench::secondsSince(t0));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_accuracy: %s\n", e.what());
    return 1;
  }
  return 0;
}
