// Pre-integration's tables for a fixed step (issue 24): the 1-D prefix
// table the marcher uses (PreIntegratedTable: 4096 rows of (P, Kr, Kg, Kb),
// built in O(4096) for any step) against Engel, Kraus and Ertl's
// original 2-D table of the segment for one step (SegmentTable: R x R
// entries of premultiplied colour and opacity in float over (front, back)
// value, read by bilinear interpolation, as the marcher reads it). Per transfer function: each table's size, its
// build time, and the 2-D table's error against the exact segment
// (PreIntegratedClassify::at) on random pieces whose value changes by up to
// `--delta` between their ends. The marcher's time per piece is measured in
// whole jobs (bench/bench_effect_jobs.sh, "pre"), not here.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "farm/render/march_frame.h"
#include "farm/transfer/preintegrated_table.h"
#include "farm/transfer/segment_table.h"
#include "farm/transfer/transfer_function.h"
#include "farm/transfer/transfer_table.h"

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Case {
  std::string name;
  farm::GaussianTransfer tf;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pre-integration's tables: the 1-D prefix table against Engel's 2-D table of a fixed step"};
  float step = 0.5f;
  std::vector<float> deltas{0.01f, 0.05f};
  int pieces = 1 << 20, repeats = 5;
  app.add_option("--step", step, "the fixed step in voxels");
  app.add_option("--delta", deltas, "largest value change between a piece's ends");
  app.add_option("--pieces", pieces, "random pieces per error figure");
  app.add_option("--repeats", repeats, "builds timed (the median is printed)");
  CLI11_PARSE(app, argc, argv);

  const std::vector<Case> cases = {
      {"Gaussian 6 curves sigma 0.05 (Taylor-Green jobs)", farm::GaussianTransfer::withDefaultColors(6, 0.05f, 0.9f)},
      {"Gaussian 6 curves sigma 0.025 (Marschner-Lobb, accuracy.md)", farm::GaussianTransfer::withDefaultColors(6, 0.025f, 0.9f)},
      {"Gaussian 6 curves sigma 0.012 (narrowed tour)", farm::GaussianTransfer::withDefaultColors(6, 0.012f, 0.9f)},
  };
  const auto median = [&](auto&& build) {
    std::vector<double> t;
    for (int i = 0; i < repeats; ++i) {
      const auto t0 = Clock::now();
      build();
      t.push_back(secondsSince(t0));
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  std::printf("pre-integration tables at step %g voxel; errors over %d random pieces, in 8-bit levels (x 255)\n\n", step, pieces);
  std::string deltaList;
  for (const float d : deltas) deltaList += (deltaList.empty() ? "" : " / ") + std::to_string(d).substr(0, 4);
  std::printf("| transfer function | table | size KiB | build ms | max d opacity (delta %s) | rms d opacity | max d colour |\n",
              deltaList.c_str());
  std::printf("| --- | --- | --- | --- | --- | --- | --- |\n");
  for (const Case& c : cases) {
    farm::TransferTable tf([&](float x) { return c.tf(x); }, step);
    const double prefixMs = 1e3 * median([&] { farm::PreIntegratedTable p(tf); });
    tf.preIntegrate();
    const farm::march::PreIntegratedClassify cls{&tf, tf.preIntegrated()};
    std::printf("| %s | 1-D prefix, 4096 rows of (P, Kr, Kg, Kb) as float pairs and increments (exact segment) | %.0f | %.3f | 0 | 0 | 0 |\n",
                c.name.c_str(), 4096.0 * farm::PreIntegratedTable::kRowFloats * sizeof(float) / 1024, prefixMs);
    for (const int res : {128, 256, 512, 1024}) {
      const double ms = 1e3 * median([&] { farm::SegmentTable t(*cls.pre, res); });
      const farm::SegmentTable table(*cls.pre, res);
      std::string maxA, rmsA, maxC;
      for (const float delta : deltas) {
        std::mt19937 rng(7);
        std::uniform_real_distribution<float> x(0.0f, 1.0f), d(-delta, delta);
        double worstA = 0, sumA = 0, worstC = 0;
        for (int i = 0; i < pieces; ++i) {
          const float xf = x(rng), xb = std::clamp(xf + d(rng), 0.0f, 1.0f);
          const farm::StepSample exact = cls.at({0.5f * (xf + xb), xf, xb}, 1.0);
          float got[4];
          table.lookup(xf, xb, got);
          const double da = std::fabs(double(got[3]) - exact.alpha);
          worstA = std::max(worstA, da), sumA += da * da;
          worstC = std::max({worstC, std::fabs(double(got[0]) - exact.r), std::fabs(double(got[1]) - exact.g),
                             std::fabs(double(got[2]) - exact.b)});
        }
        char buf[64];
        std::snprintf(buf, sizeof buf, "%s%.2f", maxA.empty() ? "" : " / ", 255 * worstA), maxA += buf;
        std::snprintf(buf, sizeof buf, "%s%.3f", rmsA.empty() ? "" : " / ", 255 * std::sqrt(sumA / pieces)), rmsA += buf;
        std::snprintf(buf, sizeof buf, "%s%.2f", maxC.empty() ? "" : " / ", 255 * worstC), maxC += buf;
      }
      std::printf("| %s | 2-D Engel, %d^2 x (r, g, b, a) float, bilinear | %.0f | %.2f | %s | %s | %s |\n", c.name.c_str(), res,
                  double(table.bytes()) / 1024, ms, maxA.c_str(), rmsA.c_str(), maxC.c_str());
    }
  }
  return 0;
}
