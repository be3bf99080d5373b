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
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <sys/utsname.h>
#include <unistd.h>

#include "bench/accuracy_request.h"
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
#include "worker/compositing/wire_format.h"

using namespace farm;
using bench::psnr;
using bench::rmse;
using bench::Timed;

namespace {

// bench/accuracy_request_text.md: how to ask for accuracy, what an estimate
// means, how it works (its paragraphs, the last ending in a newline).
std::string requestText() {
  const std::string path = std::string(VOLFARM_SOURCE_DIR) + "/bench/accuracy_request_text.md";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

struct Options {
  bool quick = false;
  std::string only;          // run only this section ("request"), for a sitting of its own
  std::string scenes;        // "request": only these scenes (comma-separated ids)
  float diagnose = 0;        // "request": at this target, every candidate's estimate against the sweep
  int repeats = 3;
  double rowBudget = 2.0;  // seconds: stop repeating a row after this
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
            const std::vector<Measured>& rows, const std::string& extraHeader = "", bool plotIt = true) {
    std::vector<double> cost, err;
    for (const Measured& r : rows) {
      cost.push_back(r.seconds);
      err.push_back(r.error);
    }
    std::vector<bool> onFront(rows.size(), false);
    for (size_t i : bench::paretoFront(cost, err)) onFront[i] = true;
    const std::string pareto = plotIt ? " Pareto |" : "", rule = plotIt ? " --- |" : "";
    md << "| series | setting | " << costLabel << " | RMSE | PSNR dB |" << (extraHeader.empty() ? "" : " " + extraHeader + " |")
       << pareto << "\n| --- | --- | --- | --- | --- |" << (extraHeader.empty() ? "" : " --- |") << rule << "\n";
    for (size_t i = 0; i < rows.size(); ++i) {
      const Measured& r = rows[i];
      md << "| " << r.series << " | " << r.setting << " | " << fmt("%.3g", r.seconds) << " | " << fmt("%.2e", r.error)
         << " | " << psnrText(r.error) << " |" << (extraHeader.empty() ? "" : " " + r.extra + " |")
         << (!plotIt ? "" : onFront[i] ? " ● |" : "  |") << '\n';
    }
    md << '\n';
    if (!plotIt) return;
    bench::SvgPlot plot;
    plot.title = plotTitle;
    plot.xLabel = costLabel + " (log scale)";
    plot.yLabel = "PSNR (dB) against the reference";
    for (const Measured& r : rows) {
      if (plot.series.empty() || plot.series.back().name != r.series) plot.series.push_back({r.series, {}});
      plot.series.back().points.push_back({r.seconds, psnr(r.error), r.setting});
    }
    plot.write(file(id + ".svg"));
    md << "![" << plotTitle << "](accuracy/" << id << ".svg)\n\n";
    std::printf("  %s: %zu rows, plot accuracy/%s.svg\n", id.c_str(), rows.size(), id.c_str());
    std::fflush(stdout);
  }

  // The frame, and beside it (name-zoom.png) a fifth of it around the upper
  // middle magnified 3x without smoothing, where aliasing shows.
  void png(const std::string& name, const PartialImage& img, Color background) {
    const ImageRGB8 full = toRGB8(img, background);
    writePng(file(name + ".png"), full);
    const int side = full.width / 5, x0 = full.width * 36 / 100, y0 = full.height * 27 / 100, k = 3;
    ImageRGB8 zoom{side * k, side * k, std::vector<uint8_t>(size_t(side * k) * size_t(side * k) * 3)};
    for (int y = 0; y < side * k; ++y)
      for (int x = 0; x < side * k; ++x)
        for (int c = 0; c < 3; ++c)
          zoom.rgb[(size_t(y) * size_t(side * k) + size_t(x)) * 3 + size_t(c)] =
              full.rgb[(size_t(y0 + y / k) * size_t(full.width) + size_t(x0 + x / k)) * 3 + size_t(c)];
    writePng(file(name + "-zoom.png"), zoom);
  }

  // `section` (its "## " heading): only that section is new; it replaces the
  // same section of the existing page (or goes before its first section), the rest stays.
  void write(const std::string& section = "") {
    const std::string path = dir_ + "/accuracy.md";
    std::string text = md.str();
    if (!section.empty() && std::filesystem::exists(path)) {
      std::ifstream in(path);
      std::stringstream old;
      old << in.rdbuf();
      const std::string page = old.str(), mine = text.substr(text.find(section));
      const size_t end = mine.find("\n## ", section.size());
      const std::string body = end == std::string::npos ? mine : mine.substr(0, end + 1);
      size_t from = page.find(section), to = std::string::npos;
      if (from != std::string::npos) {
        to = page.find("\n## ", from + section.size());
        to = to == std::string::npos ? page.size() : to + 1;
      } else {
        from = to = page.find("\n## ") == std::string::npos ? page.size() : page.find("\n## ") + 1;
      }
      text = page.substr(0, from) + body + page.substr(to);
    }
    AtomicFile f(path);
    {
      std::ofstream o(f.tempPath());
      o << text;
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
  Timed reference(float step, float termination = 1.0f) const {
    const RenderSettings s = settings(step, Classification::Point, Interpolation::Trilinear, termination);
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
// Returns the frame at the default quality (for the wire section).
PartialImage marschnerLobbKnobs(Report& rep, const Options& o) {
  const int res = o.quick ? 64 : 256, size = o.quick ? 128 : 512;
  // Without shading, as bench_renderer and issue 10's measurements: the knobs
  // of the ray march alone (shading is an effect, docs/effects.md).
  JobSpec job = bench::exampleJob("marschner-lobb");
  job.effects.shading = Shading::None;
  const JobScene scene(job, res, size);
  const float refStep = 1.0f / 16;
  std::printf("Marschner-Lobb %d^3 -> %d^2: references at step 1/16...\n", res, size);
  // Two references: without early termination for the termination knob, and
  // with the rows' threshold for the others, so that their error is the
  // knob's alone and not the termination's floor (about 5e-4 here).
  const float rowTerm = scene.job.quality.earlyTermination;
  const Timed ref = scene.reference(refStep), refTerm = scene.reference(refStep, rowTerm);
  auto& md = rep.md;
  md << "## Step, interpolation, early termination, classification (Marschner-Lobb)\n\n"
     << "Scene: " << scene.describe("marschner-lobb") << ". Reference: the same voxels at step 1/16 voxel, trilinear, "
     << "point classification (" << fmt("%.2f", ref.median) << " s); for the termination knob without early "
     << "termination, for the others with the rows' threshold " << rowTerm << ". "
     << "It measures the ray caster's own error, not the voxelisation's (that is the analytic section below). "
     << "Each knob is varied around the default (step 0.5, trilinear, termination 0.998, point).\n\n";

  const float steps[] = {4, 2, 1, 0.5f, 0.25f, 0.125f};
  const auto sweep = [&](const std::string& series, Classification c, Interpolation i) {
    std::vector<Measured> rows;
    for (float st : steps) {
      const Timed t = scene.time(scene.settings(st, c, i), o);
      rows.push_back({series, "step " + stepText(st), t.min, rmse(t.image, refTerm.image), ""});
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
  return scene.time(scene.settings(0.5f, Classification::Point), o).image;
}

// --- pre-integration on sharp transfer functions -----------------------------
struct Matched {
  std::string scene;
  float pointStep;
  double pointSeconds, pointError;
  float preStep;  // 0: none matched
  double preSeconds, preError;
};

// Returns the point-sampled frame at step 0.5.
PartialImage sharpScene(Report& rep, const Options& o, const std::string& example, const std::string& id,
                        JobScene scene, std::vector<Matched>& matched) {
  // The reference terminates as the rows do (the job's threshold), so that
  // the error is the step's and the classification's alone.
  const float term = scene.job.quality.earlyTermination;
  std::printf("%s: reference at step 1/16...\n", id.c_str());
  const Timed ref = scene.reference(1.0f / 16, term);
  // Pre-integration converges to the same integral: how far apart the two
  // classifications are at the reference step bounds the reference's own error.
  const RenderSettings preRef = scene.settings(1.0f / 16, Classification::PreIntegrated, Interpolation::Trilinear, term);
  const Timed preRefT = bench::timeRender({scene.volume.get(), nullptr, 0}, scene.camera, scene.table(preRef), preRef,
                                          1, 0, scene.effects);
  const Color bg = scene.job.image.background;
  auto& md = rep.md;
  md << "### " << id << "\n\nScene: " << scene.describe(example)
     << ". Reference: point classification at step 1/16 voxel, early termination " << term << " as in the rows ("
     << fmt("%.2f", ref.median)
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
  rep.png(id + "-reference", ref.image, bg);
  for (float target : {0.5f, 0.25f}) {
    const size_t pi = size_t(std::find(steps.begin(), steps.end(), target) - steps.begin());
    const Measured& p = rows[pi];
    Matched m{id, target, p.seconds, p.error, 0, 0, 0};
    for (size_t i = 0; i < steps.size(); ++i) {
      const Measured& q = rows[steps.size() + i];
      if (q.error <= p.error && steps[i] > m.preStep) m = {id, target, p.seconds, p.error, steps[i], q.seconds, q.error};
    }
    matched.push_back(m);
    rep.png(id + "-point-" + stepText(target), pointT[pi].image, bg);
    if (m.preStep > 0) {
      const size_t qi = size_t(std::find(steps.begin(), steps.end(), m.preStep) - steps.begin());
      rep.png(id + "-preintegrated-" + stepText(m.preStep), preT[qi].image, bg);
    }
  }
  return std::move(pointT[size_t(std::find(steps.begin(), steps.end(), 0.5f) - steps.begin())].image);
}

// Returns the shells frame at step 0.5 (for the wire section).
PartialImage preIntegration(Report& rep, const Options& o) {
  const int size = o.quick ? 128 : 512;
  auto& md = rep.md;
  md << "## Pre-integration on sharp transfer functions\n\n"
     << "Point sampling classifies each piece of a ray at its midpoint; a transfer function narrower than the value "
        "change over one step aliases (moiré, wood grain, speckle). Pre-integration (Engel, Kraus, Ertl 2001) "
        "classifies the piece from its two end values through the prefix integrals of the extinction and colour "
        "(the exact integral of the table, no 2-D table). Steps from 0.25 to 4 voxels, trilinear, the job's early termination (0.998). The Taylor-Green view is the tour's first keyframe "
        "with sigma 0.05 at 64^3, where the vorticity changes by about 2 sigma per voxel.\n\n";
  std::vector<Matched> matched;
  PartialImage shells = sharpScene(rep, o, "sphere-shells", "shells", JobScene(bench::exampleJob("sphere-shells"), o.quick ? 64 : 192, size),
             matched);
  JobSpec tg = bench::exampleJob("taylor-green-tour");
  tg.transfer.sigma = 0.05f;
  sharpScene(rep, o, "taylor-green-tour", "taylor-green-sigma-0.05", JobScene(tg, o.quick ? 32 : 64, size), matched);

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
  md << "\nImages: the reference, point at 0.5 and 0.25, pre-integrated at the matching steps; below each, a fifth "
        "of it magnified 3x (nearest neighbour), where moiré and speckle show.\n\n";
  for (const std::string id : {"shells", "taylor-green-sigma-0.05"}) {
    std::vector<std::pair<std::string, std::string>> shown = {{"reference", id + "-reference"},
                                                              {"point 0.5", id + "-point-0.5"}};
    for (float target : {0.5f, 0.25f}) {
      if (target == 0.25f) shown.push_back({"point 0.25", id + "-point-0.25"});
      for (const Matched& m : matched)
        if (m.scene == id && m.pointStep == target && m.preStep > 0 &&
            shown.back().second != id + "-preintegrated-" + stepText(m.preStep))
          shown.push_back({"preintegrated " + stepText(m.preStep), id + "-preintegrated-" + stepText(m.preStep)});
    }
    std::string head = "|", rule = "|", full = "|", zoom = "|";
    for (const auto& [title, file] : shown) {
      head += " " + id + ", " + title + " |";
      rule += " --- |";
      full += " ![](accuracy/" + file + ".png) |";
      zoom += " ![](accuracy/" + file + "-zoom.png) |";
    }
    md << head << "\n" << rule << "\n" << full << "\n" << zoom << "\n\n";
  }
  return shells;
}

// --- float16 on the compositing wire ----------------------------------------
// The frame through the wire format itself (worker/compositing/wire_format.h):
// packed and unpacked in one process, as one piece travels between ranks.
void float16Wire(Report& rep, const Options& o, const std::vector<std::pair<std::string, PartialImage>>& frames) {
  auto& md = rep.md;
  md << "## float16 on the compositing wire\n\n"
     << "Each frame at the default quality packed into the compositing wire format and unpacked "
        "(`worker/compositing/wire_format.h`, one piece, the occupied rectangle), in one process; the time is pack + "
        "unpack of the whole frame, the fastest of " << std::max(o.repeats, 5) << ". Error against the float32 frame. "
        "A piece crosses the wire once per compositing round (binary swap: log2 P rounds), each round rounding again. "
        "For scale: 8-bit output rounding alone is an RMSE of about 1.1e-03 (1/255/sqrt(12)). "
        "float32 is exact and, in one process, also the faster to pack (a copy): what float16 buys is half the bytes, "
        "i.e. wire time, which bench_compositing measures between ranks. So this knob is a table, without a plot "
        "or a Pareto front of its own.\n\n";
  std::vector<Measured> rows;
  for (const auto& [name, frame] : frames)
    for (worker::PixelEncoding enc : {worker::PixelEncoding::Float32, worker::PixelEncoding::Float16}) {
      std::vector<uint8_t> msg;
      PartialImage back;
      std::vector<double> times;
      for (int i = 0; i < std::max(o.repeats, 5); ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        worker::packPiece(frame, frame.rect(), enc, msg);
        back = worker::unpackPiece(msg.data(), msg.size(), frame.width(), frame.height(), frame.rect());
        times.push_back(bench::secondsSince(t0));
      }
      const ImageRGB8 a = toRGB8(frame, {0, 0, 0}), b = toRGB8(back, {0, 0, 0});
      size_t changed = 0;
      for (size_t i = 0; i < a.rgb.size(); i += 3)
        changed += a.rgb[i] != b.rgb[i] || a.rgb[i + 1] != b.rgb[i + 1] || a.rgb[i + 2] != b.rgb[i + 2];
      rows.push_back({name, enc == worker::PixelEncoding::Float16 ? "float16" : "float32",
                      *std::min_element(times.begin(), times.end()), rmse(back, frame),
                      fmt("%.2f MB", double(msg.size()) / 1e6) + ", " +
                          fmt("%.3f %%", 100.0 * double(changed) / double(a.rgb.size() / 3)) + ", " +
                          fmt("%.1e", double(maxAbsDifference(back, frame)))});
    }
  rep.knob("wire-float16", "", "s pack + unpack", rows, "message; 8-bit pixels changed; max abs", false);
}

// --- JPEG quality of sample images ------------------------------------------
void jpegQuality(Report& rep, const Options& o) {
  const JobSpec job = bench::exampleJob("samples-taylor-green");
  JobScene scene(job, o.quick ? 48 : job.dataset.resolution, o.quick ? 128 : job.samples.width);
  const RenderSettings s = RenderSettings::fromJob(job);
  std::vector<TransferTable> maps;
  for (int c = 0; c < job.transfer.curves; ++c) maps.push_back(makeCurveTable(job, c));
  RenderStats st;
  const std::vector<PartialImage> images =
      renderMaps({scene.volume.get(), nullptr, 0}, scene.camera, maps, s, {{0, 0, 0}, scene.volume->info().brickGrid()}, st);
  PackedStrips packed(job.transfer.curves, 1, scene.camera.width(), scene.camera.height());
  for (int c = 0; c < job.transfer.curves; ++c) packed.put(0, c, images[size_t(c)]);
  auto& md = rep.md;
  md << "## JPEG quality of sample images\n\n"
     << "The " << job.transfer.curves << " opacity maps of one view of `examples/samples-taylor-green.xml` ("
     << scene.source->info().dims.x << "^3, " << scene.camera.width() << "x" << scene.camera.height()
     << ", the job's quality), packed three per RGB strip as a samples job writes them (farm/samples/strip_packing.h, "
        "packed_jpeg.h: no colour transform, no subsampling). Cost: encoding the strips of one view, the fastest of "
     << std::max(o.repeats, 5) << ". Error: the decoded strips against the 8-bit strips (what JPEG adds to the 8-bit "
     << "quantisation). The job's default quality is " << job.samples.jpegQuality << ".\n\n";
  std::vector<Measured> rows;
  const std::string tmp = rep.file(".jpeg-probe.jpg");
  for (int q : {30, 50, 60, 70, 80, 90, 95, 100}) {
    std::vector<double> times;
    size_t bytes = 0;
    double sum = 0;
    size_t count = 0;
    for (int i = 0; i < std::max(o.repeats, 5); ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<std::vector<unsigned char>> coded;
      for (const ImageRGB8& strip : packed.strips()) coded.push_back(encodeStripJpeg(strip, q));
      times.push_back(bench::secondsSince(t0));
      if (i > 0) continue;
      for (size_t k = 0; k < coded.size(); ++k) {
        bytes += coded[k].size();
        std::ofstream(tmp, std::ios::binary).write(reinterpret_cast<const char*>(coded[k].data()), std::streamsize(coded[k].size()));
        const ImageRGB8 back = decodeJpeg(tmp);
        const double e = rmse(back, packed.strips()[k]);
        sum += e * e * double(back.rgb.size());
        count += back.rgb.size();
      }
    }
    std::filesystem::remove(tmp);
    rows.push_back({"strip JPEG", "quality " + std::to_string(q), *std::min_element(times.begin(), times.end()),
                    std::sqrt(sum / double(count)), fmt("%.1f kB", double(bytes) / 1e3)});
  }
  rep.knob("samples-jpeg", "Sample images: JPEG quality of the opacity strips", "s encode per view", rows,
           "bytes per view");
}

// --- time blend against the nearest step ------------------------------------
void timeBlend(Report& rep, const Options& o) {
  const JobSpec job = bench::exampleJob("taylor-green-tour");
  const JobScene scene(job, o.quick ? 48 : job.dataset.resolution, o.quick ? 128 : 512);
  const VolumeInfo& info = scene.source->info();
  const auto a = scene.source->loadAll(1), b = scene.source->loadAll(2);
  const RenderSettings s = scene.settings(job.quality.step, Classification::Point);
  const TransferTable table = scene.table(s);
  auto& md = rep.md;
  md << "## Time blend against the nearest step\n\n"
     << "Frames between time steps 1 and 2 of " << scene.describe("taylor-green-tour") << ", step " << s.step
     << ": blending the two steps' samples (the time-blend effect) against the nearest step alone. Reference: the "
        "same generator's field evaluated at the frame's fractional time and rendered with the same settings, so "
        "the error is the time interpolation's alone.\n\n";
  std::vector<Measured> blend, nearest;
  for (float t : {1.25f, 1.5f, 1.75f}) {
    const int n = info.dims.x;
    const auto coord = [n](int i) { return 2.0 * 3.14159265358979323846 * double(i) / double(n - 1); };
    auto exact = std::make_shared<BrickVolume>(info, info.voxelBounds());
    exact->fill([&](int i, int j, int k) {
      return float(TaylorGreen::value(coord(i), coord(j), coord(k), double(t) * TaylorGreen::kStepTime));
    });
    exact->finalize();
    RenderStats st;
    const PartialImage ref = render({exact.get(), nullptr, 0}, scene.camera, table, s, st, scene.effects);
    const float w = t - 1.0f;
    const Timed tb = bench::timeRender({a.get(), b.get(), w}, scene.camera, table, s, o.repeats, o.rowBudget, scene.effects);
    const Timed tn = bench::timeRender({w < 0.5f ? a.get() : b.get(), nullptr, 0}, scene.camera, table, s, o.repeats,
                                       o.rowBudget, scene.effects);
    blend.push_back({"time blend", fmt("t %g", t), tb.min, rmse(tb.image, ref), ""});
    nearest.push_back({"nearest step", fmt("t %g", t), tn.min, rmse(tn.image, ref), ""});
  }
  blend.insert(blend.end(), nearest.begin(), nearest.end());
  rep.knob("time-blend", "Taylor-Green between steps: time blend against nearest step", "s/frame", blend);
}

// --- Marschner-Lobb against its analytic field -------------------------------
void analyticField(Report& rep, const Options& o) {
  JobSpec job = bench::exampleJob("marschner-lobb");
  job.effects.shading = Shading::None;  // the analytic march does not shade
  const int size = o.quick ? 64 : 128;
  const std::vector<int> resolutions = o.quick ? std::vector<int>{32, 64} : std::vector<int>{64, 128, 256};
  auto& md = rep.md;
  md << "## Marschner-Lobb against its analytic field\n\n"
     << "The transfer function and view of `examples/marschner-lobb.xml` without shading, into " << size << "x" << size
     << ", at several resolutions of the voxel grid. Reference, per resolution: a plain ray march of the analytic "
        "field itself (farm/render/analytic_march.h, step 1/16 voxel, no voxels), as in "
        "tests/farm/marschner_lobb_test.cpp. The error now includes the voxelisation: each resolution has a floor "
        "that a smaller step cannot pass. The opacity is per voxel, so each resolution is its own picture.\n\n";
  std::vector<Measured> rows;
  for (int res : resolutions) {
    const JobScene scene(job, res, size);
    const RenderSettings fine = scene.settings(1.0f / 16, Classification::Point, Interpolation::Trilinear, 1.0f);
    const auto t0 = std::chrono::steady_clock::now();
    const PartialImage ref = marchAnalytic(scene.source->info(), scene.table(fine), scene.camera, MarschnerLobb::value);
    std::printf("  analytic reference %d^3: %.1f s\n", res, bench::secondsSince(t0));
    for (float st : {2.0f, 1.0f, 0.5f, 0.25f}) {
      const Timed t = scene.time(scene.settings(st, Classification::Point), o);
      rows.push_back({std::to_string(res) + "^3", "step " + stepText(st), t.min, rmse(t.image, ref), ""});
    }
  }
  rep.knob("ml-analytic", "Marschner-Lobb against the analytic field", "s/frame", rows);
}


// --- accuracy on request -------------------------------------------------------
// The estimate's cost as a user's video job pays it: examples/taylor-green-tour.xml
// through farm-render on 2 ranks, its own step with the estimate (the default)
// and without, alternated, and with a target.
void estimateCostOnVideo(std::ostringstream& md, const Options& o, const std::string& dir) {
  namespace rq = bench::request;
  const std::string own = "<quality step=\"0.75\" early-termination=\"0.998\" interpolation=\"trilinear\"";
  const int ranks = 2, rounds = o.quick ? 1 : 2;
  std::printf("request video-cost: %d rounds...\n", rounds);
  rq::VideoRun off, on;
  off.cpuSeconds = on.cpuSeconds = std::numeric_limits<double>::infinity();
  for (int i = 0; i < rounds; ++i) {
    rq::VideoRun a = rq::videoRun("taylor-green-tour", own + " estimate=\"false\"/>", ranks, dir, "tour-off");
    rq::VideoRun b = rq::videoRun("taylor-green-tour", own + "/>", ranks, dir, "tour-on");
    std::printf("  off %.1f CPU s, on %.1f CPU s\n", a.cpuSeconds, b.cpuSeconds);
    if (a.cpuSeconds < off.cpuSeconds) off = a;
    if (b.cpuSeconds < on.cpuSeconds) on = b;
  }
  const rq::VideoRun target =
      rq::videoRun("taylor-green-tour", "<quality target-psnr=\"40\" interpolation=\"trilinear\"/>", ranks, dir, "tour-40");
  std::printf("  target 40: %.1f CPU s\n", target.cpuSeconds);
  double load[3] = {0, 0, 0};
  getloadavg(load, 3);
  md << "### The estimate's cost on a video job\n\n"
     << "`examples/taylor-green-tour.xml` (640x360, 200 frames, time blend) through `farm-render` on " << ranks
     << " ranks, as a user runs it: the CPU seconds of every rank (the work; on this shared machine the wall time "
        "mostly measures waiting), the least of "
     << rounds << " alternated runs of each of the first two, the wall seconds beside them (load average "
     << fmt("%.1f", load[0])
     << " at the end); the statistics' own accounting (the estimate's CPU seconds and samples against the job's) "
        "beside it.\n\n"
     << "| quality | CPU s | wall s | estimated psnr line | accuracy line |\n| --- | --- | --- | --- | --- |\n";
  for (const rq::VideoRun* r : std::initializer_list<const rq::VideoRun*>{&off, &on, &target})
    md << "| `" << r->quality << "` | " << fmt("%.1f", r->cpuSeconds) << " | " << fmt("%.1f", r->seconds) << " | "
       << (r->accuracyLine.empty() ? "none" : r->accuracyLine) << " | " << (r->costLine.empty() ? "none" : r->costLine)
       << " |\n";
  md << "\nThe estimate with the job's own step costs "
     << fmt("%+.1f", 100.0 * (on.cpuSeconds - off.cpuSeconds) / off.cpuSeconds)
     << " % of the whole job's CPU time here.\n\n";
}

void accuracyOnRequest(Report& rep, const Options& o) {
  namespace rq = bench::request;
  const int size = o.quick ? 128 : 512;
  const std::string dir = rep.file("request-data");
  std::filesystem::create_directories(dir);
  std::vector<std::function<rq::Scene()>> makers;
  const auto want = [&](const std::string& id) {
    return o.scenes.empty() || ("," + o.scenes + ",").find("," + id + ",") != std::string::npos;
  };
  const std::string t1 = rq::importScan(dir, "t1", rq::kT1, farm::VolumeFormat::Nifti, {}, -INFINITY, "t1");
  farm::RawLayout brainRaw;
  brainRaw.dims = {128, 128, 84};
  brainRaw.headerBytes = 62;
  brainRaw.spacing = {1, 1, 1.5f};
  const std::string brain = rq::importScan(dir, "brain", rq::kBrainSmall, farm::VolumeFormat::Raw, brainRaw, 10, "density");
  const std::string t1Cut = rq::importScan(dir, "t1-threshold-60", rq::kT1, farm::VolumeFormat::Nifti, {}, 60, "t1");
  std::vector<std::pair<std::string, std::function<rq::Scene()>>> scenes = {
      {"t1-head", [&] { return rq::scanScene("t1-head", "t1-head", t1, "t1", size, "the ITK T1 head (128x128x62, 2x2x3 mm)"); }},
      {"brainsmall", [&] { return rq::scanScene("brainsmall", "brain", brain, "density", size, "VolPack's brainsmall MRI (threshold 10), a zenith-180 pole view"); }},
      {"t1-thresholded", [&] { return rq::scanScene("t1-thresholded", "t1-head", t1Cut, "t1", size, "the T1 head imported with --threshold 60 (a sharp cut into the tissue)"); }},
      {"shells", [&] { return rq::generatorScene("shells", "sphere-shells", o.quick ? 64 : 192, size); }},
      {"ml-128", [&] { return rq::generatorScene("ml-128", "marschner-lobb", o.quick ? 48 : 128, size); }},
      {"ml-256", [&] { return rq::generatorScene("ml-256", "marschner-lobb", o.quick ? 64 : 256, size); }},
      {"tg-narrow", [&] {
         rq::Scene s = rq::generatorScene("tg-narrow", "taylor-green-tour", o.quick ? 48 : 96, size, [](farm::JobSpec& j) {
           j.kind = farm::JobKind::Image;
           j.keyframes.resize(1);
           j.transfer.sigma = 0.012f;
           j.effects = {};
         });
         s.description += ", curves narrowed to sigma 0.012 (the tour has 0.04)";
         return s;
       }},
      {"t1-pole", [&] {
         return rq::scanScene("t1-pole", "t1-head", t1, "t1", size, "the T1 head seen from the north pole (zenith 0)",
                              [](farm::JobSpec& j) { j.keyframes.front().zenith = 0; j.keyframes.front().azimuth = 0; });
       }},
      {"ml-128-3-ranks", [&] {
         rq::Scene s = rq::generatorScene("ml-128-3-ranks", "marschner-lobb", o.quick ? 48 : 128, size);
         s.ranks = 3;
         std::ifstream in(std::string(VOLFARM_SOURCE_DIR) + "/examples/marschner-lobb.xml");
         std::stringstream text;
         text << in.rdbuf();
         s.jobFile = std::regex_replace(text.str(), std::regex("resolution=\"[0-9]+\""),
                                        "resolution=\"" + std::to_string(o.quick ? 48 : 128) + "\"");
         s.jobFile = std::regex_replace(s.jobFile, std::regex("width=\"512\" height=\"512\" format=\"png\""),
                                        "width=\"" + std::to_string(size) + "\" height=\"" + std::to_string(size) + "\" format=\"raw\"");
         s.description = "`examples/marschner-lobb.xml` at " + std::to_string(o.quick ? 48 : 128) +
                         "^3 through farm-render on 3 ranks in one render group (data-parallel: every rank holds a third; "
                         "the pilot and the checks render through the group)";
         return s;
       }},
  };
  auto& md = rep.md;
  {
    double load[3] = {0, 0, 0};
    getloadavg(load, 3);
    char date[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    md << "## Accuracy on request\n\n"
       << "This section's sitting: `bench_accuracy" << (o.quick ? " --quick" : "") << (o.only.empty() ? "" : " --only request")
       << "` on " << date << ", load average " << fmt("%.1f", load[0])
       << " at its start (other engineers build on this 2-core machine; compare within the section).\n\n";
  }
  // The prose of the section is one text, bench/accuracy_request_text.md,
  // written as the docs say it (CTest's accuracy_docs_text checks that
  // docs/accuracy.md holds it word for word); the tables below are this run's.
  md << requestText() << "\n"
     << "### The proof\n\n"
        "Per scene and target, that flow in one process "
        "(LocalPilot: the same estimate and check a farm-render job runs through its render groups), against a "
        "sweep of every uniform setting of the ladder ("
     << farm::candidateSettings({}).size()
     << " settings) rendered at the output's size. On scenes not tuned for the estimate: the real scans in Debian "
        "packages, a thresholded scan, sharp shells, Marschner-Lobb at two resolutions, Taylor-Green with narrow "
        "curves, a pole view and a 3-rank data-parallel run (through farm-render itself). p99.9: the 99.9th percentile "
        "over pixels of a pixel's largest channel error, in 8-bit levels. "
        "Time: the CPU seconds (every render thread) of one frame at the setting, the least of up to "
     << (o.quick ? 1 : 2) << " renders in this sitting: the work, which other engineers' builds on this shared machine "
        "disturb far less than the wall time; the estimate's seconds: the CPU seconds of the pilot and of the frame's "
        "check (its share of the job is that over the frame's); the time ratio: the chosen setting's frame over the "
        "sweep's cheapest that truly meets the target (measured PSNR >= target).\n\n";
  rq::Goals goals;
  for (auto& [id, make] : scenes) {
    if (!want(id)) continue;
    std::printf("request %s: building...\n", id.c_str());
    rq::Scene scene = make();
    const auto t0 = std::chrono::steady_clock::now();
    const farm::PilotRender converged = farm::renderLocal(scene.job, *scene.volume, scene.view, farm::convergedSetting());
    const double convergedSeconds = bench::secondsSince(t0);
    std::printf("  converged %.2f s; sweep...\n", convergedSeconds);
    const std::vector<rq::SweepRow> rows = rq::sweep(scene, converged.image, o.quick ? 1 : 2, o.rowBudget / 4);
    std::vector<rq::TargetRow> out;
    for (float target : {35.0f, 40.0f, 45.0f, 50.0f}) {
      out.push_back(scene.ranks > 1 ? rq::mpiRow(scene, target, rows, converged.image, dir)
                                    : rq::localRow(scene, target, rows, target == o.diagnose));
      rq::tally(goals, out.back());
      const rq::TargetRow& r = out.back();
      std::printf("  target %g: %s est %s measured %s\n", double(target),
                  r.refused ? "refused" : rq::settingShort(r.setting).c_str(), farm::psnrText(r.estimate).c_str(),
                  farm::psnrText(r.measured.psnr).c_str());
    }
    md << "#### " << id << "\n\n" << scene.description << ", " << scene.view.width << "x" << scene.view.height
       << "; converged render " << fmt("%.2f", convergedSeconds) << " s.\n\n";
    rq::table(md, out);
  }
  md << "#### Goals\n\n"
     << "| goal | rows | share |\n| --- | --- | --- |\n"
     << "| measured >= target - 1 dB (every row) | " << goals.met << " of " << goals.counted() << " | "
     << fmt("%.0f %%", 100.0 * goals.met / std::max(1, goals.counted())) << " |\n"
     << "| abs(estimate - measured) <= 2 dB (>= 90 % of rows) | " << goals.close << " of " << goals.counted() << " | "
     << fmt("%.0f %%", 100.0 * goals.close / std::max(1, goals.counted())) << " |\n"
     << "| time <= 1.3x the sweep's cheapest (>= 80 % of rows) | " << goals.cheap << " of " << goals.counted() << " | "
     << fmt("%.0f %%", 100.0 * goals.cheap / std::max(1, goals.counted())) << " |\n\n"
     << "Rows counted: " << goals.counted() << " of " << goals.rows << "; " << goals.refusedRight
     << " refused a target no setting of the sweep meets (right), " << goals.refusedWrong
     << " refused one the sweep meets (counted as failing every goal).\n\n";
  std::printf("  goals: met %d, close %d, cheap %d of %d (refused right %d, wrong %d)\n", goals.met, goals.close,
              goals.cheap, goals.counted(), goals.refusedRight, goals.refusedWrong);
  if (want("video-cost")) estimateCostOnVideo(md, o, dir);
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
  app.add_option("--only", o.only, "run only this section: request (accuracy on request)");
  app.add_option("--scenes", o.scenes, "with --only request: these scenes only (comma-separated)");
  app.add_option("--diagnose", o.diagnose, "with --only request: at this target (35, 40, 45 or 50 dB), print every candidate's estimate against the sweep");
  CLI11_PARSE(app, argc, argv);
  if (o.quick) o.repeats = 1;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress lines show as they happen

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
           << o.rowBudget << " s): the fastest render is the one least disturbed by other work on the machine. "
           << "Compare ratios within one run, not across runs. Error: RMSE of the final RGB over black, float, [0, 1] units, over all pixels; PSNR = 20 log10(1 / "
           << "RMSE). In every plot the grey band and the black rings mark the Pareto front: the settings that no "
           << "other setting of the same plot beats in both time and error (● in the tables).\n\n";
    accuracyOnRequest(rep, o);
    if (o.only.empty()) {
      std::vector<std::pair<std::string, PartialImage>> frames;
      frames.emplace_back("Marschner-Lobb", marschnerLobbKnobs(rep, o));
      frames.emplace_back("shells", preIntegration(rep, o));
      float16Wire(rep, o, frames);
      jpegQuality(rep, o);
      timeBlend(rep, o);
      analyticField(rep, o);
    }
    if (o.only.empty()) rep.md << "\nWhole run: " << fmt("%.0f", bench::secondsSince(t0)) << " s.\n";
    rep.write(o.only.empty() ? "" : "## Accuracy on request\n");
    std::printf("wrote %s/accuracy.md in %.0f s\n", o.out.c_str(), bench::secondsSince(t0));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_accuracy: %s\n", e.what());
    return 1;
  }
  return 0;
}
