// What accuracy costs in time: the ray caster on the Marschner-Lobb signal.
//
// Prints throughput (samples per second per thread, time per frame) at the
// default quality for 1 thread and for all threads, then a table of step x
// interpolation x early-termination threshold against time and error, written
// as CSV and plotted (PSNR against time) through gnuplot.
//
// The error reference is a render of the same voxels with a fine step (1/32
// voxel), trilinear, no early termination: it measures the ray caster's own
// error (step, interpolation kind, termination), not how well 256^3 voxels
// represent the analytic field (that convergence is a test, not a benchmark).
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_measure.h"
#include "bench/bench_scenes.h"
#include "farm/core/atomic_file.h"
#include "farm/image/image.h"
#include "farm/image/image_io.h"
#include "farm/render/frame_setup.h"
#include "farm/render/raycaster.h"
#include "farm/render/raycaster_simd.h"
#include "farm/transfer/transfer_function.h"
#include "farm/transfer/transfer_table.h"
#include "farm/volume/generators.h"

using namespace farm;
using bench::name;
using bench::psnr;
using bench::rmse;
using bench::terminationName;
using bench::Timed;

namespace {


struct Scene {
  BrickVolumePtr volume;
  Camera camera;
  GaussianTransfer tf;
};

// Renders through bench::timeRender with the table baked once, outside the
// clock (4096 entries: microseconds, and a video job bakes it once per keyframe pair).
Timed timeRender(const Scene& scene, const RenderSettings& s, int repeats,
                 double budget = std::numeric_limits<double>::infinity()) {
  TransferTable table([&](float x) { return scene.tf(x); }, s.step);
  if (s.classification == Classification::PreIntegrated) table.preIntegrate();
  return bench::timeRender({scene.volume.get(), nullptr, 0}, scene.camera, table, s, repeats, budget);
}

struct Row {
  float step;
  Interpolation interpolation;
  float termination;
  Timed timed;
  double rmse, psnr;
};

void writeCsv(const std::string& path, const std::vector<Row>& rows, int threads) {
  AtomicFile file(path);
  {
    std::ofstream out(file.tempPath());
    out << "step_voxels,interpolation,early_termination,threads,renders,time_median_s,time_min_s,samples,"
           "rays,rays_terminated_early,rmse,psnr_db\n";
    for (const Row& r : rows)
      out << r.step << ',' << name(r.interpolation) << ',' << r.termination << ',' << threads << ','
          << r.timed.renders << ',' << r.timed.median << ',' << r.timed.min << ',' << r.timed.stats.samples << ','
          << r.timed.stats.rays << ',' << r.timed.stats.raysTerminatedEarly << ',' << r.rmse << ',' << r.psnr
          << '\n';
    if (!out) throw std::runtime_error("cannot write " + file.tempPath());
  }
  file.commit();
}

// One series per interpolation x termination, points labelled by step; the
// data goes inline (datablocks) so the script stands alone next to the plot.
bool writePlot(const std::string& pngPath, const std::vector<Row>& rows, const std::string& title, int threads,
               int repeats) {
  const std::string script = pngPath + ".gp";
  {
    std::ofstream gp(script);
    gp << "set terminal pngcairo size 1100,720 font 'Sans,11'\n"
       << "set output '" << pngPath << "'\n"
       << "set title '" << title << "'\n"
       << "set xlabel 'time per frame (s, median of up to " << repeats << ", " << threads << " threads, log scale)'\n"
       << "set ylabel 'PSNR vs step-1/32 trilinear reference (dB)'\n"
       << "set logscale x\nset grid\nset key outside right top title 'interpolation, termination'\n";
    const Interpolation interps[] = {Interpolation::Trilinear, Interpolation::Nearest};
    const float terms[] = {0.9f, 0.99f, 0.998f, 1.0f};
    const char* colours[2][4] = {{"#9ecae1", "#4292c6", "#08519c", "#08306b"},
                                 {"#fcae91", "#fb6a4a", "#cb181d", "#67000d"}};
    const int points[4] = {6, 7, 9, 5};
    std::ostringstream plot;
    plot << "plot ";
    int series = 0;
    for (int i = 0; i < 2; ++i)
      for (int t = 0; t < 4; ++t) {
        gp << "$s" << series << " << EOD\n";
        for (const Row& r : rows)
          if (r.interpolation == interps[i] && r.termination == terms[t])
            gp << r.timed.median << ' ' << r.psnr << " \"" << r.step << "\"\n";
        gp << "EOD\n";
        const std::string label = std::string(name(interps[i])) + ", " + terminationName(terms[t]);
        if (series) plot << ", \\\n     ";
        plot << "$s" << series << " using 1:2 with linespoints lw 2 pt " << points[t] << " ps 1.3 lc rgb '"
             << colours[i][t] << "' title '" << label << "'";
        // Labels only on the default termination (0.998) of each interpolation:
        // the others sit on top of it at large steps.
        if (t == 2)
          plot << ", $s" << series << " using 1:2:3 with labels offset " << (i == 0 ? "-1.6,0.9" : "1.4,-0.9")
               << " tc rgb '" << colours[i][t] << "' notitle";
        ++series;
      }
    gp << "set label 1 'labels: step in voxels' at graph 0.02, graph 0.05\n" << plot.str() << "\n";
  }
  const std::string cmd = "gnuplot '" + script + "'";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Ray caster benchmark: Marschner-Lobb throughput and accuracy against time"};
  int resolution = 256, width = 512, height = 512, repeats = 3, threads = int(tbb::info::default_concurrency());
  float azimuth = 30, zenith = 60, referenceStep = 1.0f / 32.0f;
  double rowBudget = 4.0;
  std::string csv = "bench_renderer.csv", plot = "bench_renderer.png", frameImage = "bench_renderer_frame.png";
  bool quick = false, throughputOnly = false;
  std::vector<std::string> onlyPaths;
  std::vector<std::string> classifications{"point", "preintegrated"};
  app.add_option("--resolution", resolution, "voxels per axis")->check(CLI::Range(16, 1024));
  app.add_option("--width", width, "image width")->check(CLI::Range(16, 8192));
  app.add_option("--height", height, "image height")->check(CLI::Range(16, 8192));
  app.add_option("--repeats", repeats, "renders per measurement (median)")->check(CLI::Range(1, 100));
  app.add_option("--threads", threads, "threads of the 'all threads' runs")->check(CLI::Range(1, 1024));
  app.add_option("--row-budget", rowBudget, "table: stop repeating a row after this many seconds");
  app.add_option("--azimuth", azimuth, "degrees");
  app.add_option("--zenith", zenith, "degrees");
  app.add_option("--reference-step", referenceStep, "step of the error reference, voxels")
      ->check(CLI::Range(1e-3, 1.0));
  app.add_option("--csv", csv, "accuracy table as CSV");
  app.add_option("--plot", plot, "PSNR against time plot (PNG, through gnuplot)");
  app.add_option("--image", frameImage, "the default-quality frame as PNG (to look at)");
  app.add_flag("--quick", quick, "128^3 into 256x256, 1 repeat (a smoke run)");
  app.add_flag("--throughput-only", throughputOnly, "only the scalar-against-SIMD throughput table");
  app.add_option("--paths", onlyPaths, "throughput: only these paths (scalar, AVX3, AVX2, SSE4)");
  app.add_option("--classifications", classifications, "throughput: point, preintegrated");
  CLI11_PARSE(app, argc, argv);
  if (quick) {
    resolution = 128;
    width = height = 256;
    repeats = 1;
  }

  try {
    std::printf("volfarm bench_renderer: Marschner-Lobb %d^3 -> %dx%d, azimuth %g zenith %g zoom 1, "
                "TF of examples/marschner-lobb.xml, no shading, brick-DDA space skipping\n",
                resolution, width, height, azimuth, zenith);
    const auto g0 = std::chrono::steady_clock::now();
    auto source = makeMarschnerLobb(resolution);
    Scene scene{source->loadAll(0), makeCamera({azimuth, zenith, 1}, source->info(), width, height),
                bench::exampleTransfer("marschner-lobb")};
    std::printf("volume generated in %.2f s (%zu bricks stored, %.0f MB)\n\n",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - g0).count(),
                scene.volume->storedBricks(), double(scene.volume->memoryBytes()) / 1e6);

    // --- throughput at the default quality: scalar reference against SIMD packets ---
    const RenderSettings defaults;  // what farm-render does unless the job says otherwise
    std::vector<std::string> paths{"scalar"};
    for (const std::string& t : simd::targets()) paths.push_back(t);
    if (!onlyPaths.empty()) {
      std::vector<std::string> kept;
      for (const std::string& p : paths)
        if (std::find(onlyPaths.begin(), onlyPaths.end(), p) != onlyPaths.end()) kept.push_back(p);
      paths = kept;
    }
    std::printf("Default quality (step %g voxel, %s, early termination %g), median of %d. Paths: the scalar "
                "reference, then SIMD packets on each instruction set this CPU runs (farm-render dispatches to "
                "the first: %s):\n",
                defaults.step, name(defaults.interpolation), defaults.earlyTermination, repeats,
                simd::nameOf(simd::marcherOf("")));
    std::printf("  %-15s  %-6s  %7s  %9s  %12s  %11s  %18s  %9s  %10s  %9s  %10s\n", "classification", "path",
                "threads", "s/frame", "samples", "M samples/s", "M samples/s/thread", "vs scalar", "CPU s", "M/CPU-s",
                "max |d|");
    double oneThread = 0, allThreads = 0;
    std::vector<int> threadCounts{1};
    if (threads > 1) threadCounts.push_back(threads);
    for (const Classification cls : {Classification::Point, Classification::PreIntegrated}) {
      if (std::find(classifications.begin(), classifications.end(),
                    cls == Classification::Point ? "point" : "preintegrated") == classifications.end())
        continue;
      for (int n : threadCounts) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(n));
        double scalarTime = 0, scalarCpu = 0;
        PartialImage scalarImage;
        for (const std::string& path : paths) {
          RenderSettings s = defaults;
          s.classification = cls;
          s.marcher = path;
          const Timed t = timeRender(scene, s, repeats);
          if (path == "scalar") scalarTime = t.median, scalarCpu = t.cpuMedian, scalarImage = t.image;
          const double rate = double(t.stats.samples) / t.median / 1e6;
          const bool dispatched = path == simd::nameOf(simd::marcherOf(""));
          if (cls == Classification::Point && dispatched) {
            if (n == 1) {
              oneThread = t.median;
              writePng(frameImage, toRGB8(t.image, {0, 0, 0}));
            }
            allThreads = t.median;
          }
          // Against the scalar row, when --paths ran it first.
          const bool haveScalar = scalarTime > 0;
          char ratio[32] = "-", diff[32] = "-";
          if (haveScalar) {
            std::snprintf(ratio, sizeof ratio, "%.2f", scalarTime / t.median);
            std::snprintf(diff, sizeof diff, "%.2e", double(maxAbsDifference(t.image, scalarImage)));
          }
          std::printf("  %-15s  %-6s  %7d  %9.3f  %12llu  %11.1f  %18.1f  %9s  %10.3f  %9.1f  %10s\n",
                      cls == Classification::Point ? "point" : "pre-integrated", path.c_str(), n, t.median,
                      static_cast<unsigned long long>(t.stats.samples), rate, rate / n, ratio, t.cpuMedian,
                      double(t.stats.samples) / t.cpuMedian / 1e6, diff);
          (void)scalarCpu;
          std::fflush(stdout);
        }
      }
    }
    std::printf("  frame written to %s (the dispatched path, 1 thread)\n\n", frameImage.c_str());
    if (throughputOnly) return 0;

    // --- accuracy against time -------------------------------------------
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    RenderSettings refSettings;
    refSettings.step = referenceStep;
    refSettings.earlyTermination = 1.0f;
    const Timed reference = timeRender(scene, refSettings, 1);
    std::printf("Error reference: the same %d^3 voxels rendered at step %g voxel, trilinear, no early termination "
                "(%.1f s, %llu samples). It is NOT the analytic field: the error below is the ray caster's "
                "(step, interpolation, termination), not the voxelisation's.\n",
                resolution, referenceStep, reference.median,
                static_cast<unsigned long long>(reference.stats.samples));
    std::printf("Error = RMSE of the final RGB over black (float, [0,1] units, all %dx%d pixels); "
                "PSNR = 20 log10(1 / RMSE). %d threads, median of %d (1 once a row has taken %g s).\n"
                "Termination 0.998 is the default of farm-render (job_spec.h); 'off' is 1.0.\n\n",
                width, height, threads, repeats, rowBudget);

    std::vector<Row> rows;
    std::printf("  %6s  %-9s  %5s  %9s  %9s  %13s  %9s  %10s  %8s\n", "step", "interp", "term", "s/frame",
                "min s", "samples", "early %", "RMSE", "PSNR dB");
    for (Interpolation interp : {Interpolation::Trilinear, Interpolation::Nearest})
      for (float term : {0.9f, 0.99f, 0.998f, 1.0f})
        for (float step : {2.0f, 1.0f, 0.5f, 0.25f, 0.125f}) {
          RenderSettings s;
          s.step = step;
          s.interpolation = interp;
          s.earlyTermination = term;
          Timed t = timeRender(scene, s, repeats, rowBudget);
          const double e = rmse(t.image, reference.image);
          rows.push_back({step, interp, term, std::move(t), e, psnr(e)});
          const Row& r = rows.back();
          const double early = r.timed.stats.rays ? 100.0 * double(r.timed.stats.raysTerminatedEarly) /
                                                        double(r.timed.stats.rays)
                                                  : 0.0;
          std::printf("  %6g  %-9s  %5s  %9.3f  %9.3f  %13llu  %9.1f  %10.3e  %8.2f\n", step, name(interp),
                      terminationName(term).c_str(), r.timed.median, r.timed.min,
                      static_cast<unsigned long long>(r.timed.stats.samples), early, r.rmse, r.psnr);
          std::fflush(stdout);
        }

    // --- the peer, quoted -------------------------------------------------
    auto ours = [&](float step, float term) {
      for (const Row& r : rows)
        if (r.step == step && r.interpolation == Interpolation::Trilinear && r.termination == term)
          return r.timed.median;
      return 0.0;
    };
    std::printf("\nPeer reference, QUOTED from /work/shared/STACK.md (\"The peer to beat\"), NOT measured now:\n"
                "  ParaView 5.11 pvbatch, ML 256^3, 512x512, 0.5 voxel: 0.45 s/frame (1 rank, GPU ray caster on "
                "llvmpipe, both cores)\n"
                "  VTK CPU fixed-point ray caster, 2 threads: 0.48 s at 0.5 voxel, 0.40 at 1, 0.23 at 2\n"
                "  (both renderers measured side by side at equal error: bench/peer/compare_paraview.sh,\n"
                "  docs/benchmarks.md \"Against ParaView 5.11\")\n");
    std::printf("  volfarm measured now (trilinear, %d threads, %d^3 -> %dx%d):\n", threads, resolution, width,
                height);
    const struct { float step; double vtk; } peers[] = {{0.5f, 0.48}, {1.0f, 0.40}, {2.0f, 0.23}};
    for (const auto& p : peers)
      std::printf("    step %-4g  volfarm %.3f s (term 0.99), %.3f s (term 0.998)   VTK (quoted) %.2f s%s\n",
                  p.step, ours(p.step, 0.99f), ours(p.step, 0.998f), p.vtk,
                  p.step == 0.5f ? "   ParaView (quoted) 0.45 s" : "");
    std::printf("  aim (STACK.md): a fifth of ParaView's 0.45 s or less, i.e. <= 0.09 s/frame at 0.5 voxel; now "
                "%.3f s at term 0.998 (%.2fx ParaView's time)\n",
                ours(0.5f, 0.998f), ours(0.5f, 0.998f) / 0.45);
    if (resolution != 256 || width != 512 || height != 512)
      std::printf("  (not like for like: this run is not 256^3 -> 512x512)\n");
    std::printf("  1 thread at the default quality: %.3f s/frame; all threads: %.3f s/frame\n", oneThread,
                allThreads);

    writeCsv(csv, rows, threads);
    std::printf("\nCSV: %s\n", csv.c_str());
    std::ostringstream title;
    title << "Marschner-Lobb " << resolution << "^3 -> " << width << "x" << height
          << ": accuracy vs time (reference: same voxels, step 1/" << int(std::lround(1.0 / referenceStep))
          << " voxel)";
    if (writePlot(plot, rows, title.str(), threads, repeats))
      std::printf("plot: %s (gnuplot script %s.gp)\n", plot.c_str(), plot.c_str());
    else
      std::printf("plot: gnuplot failed (is gnuplot-nox installed?); script left at %s.gp\n", plot.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_renderer: %s\n", e.what());
    return 1;
  }
  return 0;
}
