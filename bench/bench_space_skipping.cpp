// Empty-space skipping measured: SpaceSkipping::BrickDda vs EmbreeBvh vs None
// on a dense volume and on two sparse transfer functions of a sparse volume.
//
// Skipping must never change the image (transfer_table.h: a brick is skipped
// only when every value it can produce maps to zero opacity), so each case
// also prints the largest pixel difference from None. The issue asks to
// measure both skipping methods and keep the faster: this prints the verdict.
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bench/bench_scenes.h"
#include "farm/image/image.h"
#include "farm/image/image_io.h"
#include "farm/render/frame_setup.h"
#include "farm/render/raycaster.h"
#include "farm/transfer/transfer_function.h"
#include "farm/transfer/transfer_table.h"
#include "farm/volume/generators.h"

using namespace farm;

namespace {

using TransferFn = std::function<ColorAlpha(float)>;

// examples/marschner-lobb.xml (the same TF as bench_renderer).
TransferFn marschnerLobbTransfer() {
  const GaussianTransfer tf = bench::exampleTransfer("marschner-lobb");
  return [tf](float x) { return tf(x); };
}

// A flat-topped window of opacity `alpha` over [lo, hi] with 0.05-wide ramps,
// zero elsewhere: shows the shells whose value lies in the window. Sphere
// shells hold 0.25, 0.5, 0.75 and 1 (inner to outer) on background 0.
TransferFn windowTransfer(float lo, float hi, Color c, float alpha) {
  std::vector<TransferPoint> p{{0, c, 0}, {lo - 0.05f, c, 0}, {lo, c, alpha}, {hi, c, alpha}, {hi + 0.05f, c, 0}};
  if (hi >= 1) p.pop_back();  // the window reaches the top of the range
  p.push_back({1, c, hi >= 1 ? alpha : 0});
  const PiecewiseTransfer tf(p);
  return [tf](float x) { return tf(x); };
}

struct Case {
  std::string name, description;
  BrickVolumePtr volume;
  TransferFn tf;
};

struct Measured {
  SpaceSkipping mode;
  double median = 0, min = 0;
  RenderStats stats;
  PartialImage image;
};

const char* name(SpaceSkipping s) {
  switch (s) {
    case SpaceSkipping::BrickDda: return "BrickDda";
    case SpaceSkipping::EmbreeBvh: return "EmbreeBvh";
    case SpaceSkipping::None: return "None";
  }
  return "?";
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Rounds are interleaved (D, E, N, D, E, N, ...) so that a colleague's build
// on the other core loads every mode alike rather than one of them.
std::vector<Measured> measure(const Case& c, const Camera& cam, float step, int repeats) {
  const TransferTable table(c.tf, step);
  const FrameVolume frame{c.volume.get(), nullptr, 0};
  const SpaceSkipping modes[] = {SpaceSkipping::BrickDda, SpaceSkipping::EmbreeBvh, SpaceSkipping::None};
  std::vector<Measured> out;
  std::vector<std::vector<double>> times(3);
  for (SpaceSkipping m : modes) out.push_back({m, 0, 0, {}, {}});
  for (int r = 0; r < repeats; ++r)
    for (size_t i = 0; i < 3; ++i) {
      RenderSettings s;
      s.step = step;
      s.skipping = modes[i];
      RenderStats st;
      const auto t0 = std::chrono::steady_clock::now();
      PartialImage img = render(frame, cam, table, s, st);
      times[i].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (r == 0) {
        out[i].stats = st;
        out[i].image = std::move(img);
      }
    }
  for (size_t i = 0; i < 3; ++i) {
    out[i].median = median(times[i]);
    out[i].min = *std::min_element(times[i].begin(), times[i].end());
  }
  return out;
}

// Bricks that hold data, and those of them the TF leaves non-transparent:
// what any range-based skipping can hope to skip.
void brickCensus(const Case& c, float step, size_t& occupied, size_t& visible, size_t& total) {
  const TransferTable table(c.tf, step);
  const BrickVolume& v = *c.volume;
  const Vec3i g = v.brickGrid();
  total = size_t(g.x) * size_t(g.y) * size_t(g.z);
  occupied = v.occupiedBricks().size();
  visible = 0;
  for (int z = 0; z < g.z; ++z)
    for (int y = 0; y < g.y; ++y)
      for (int x = 0; x < g.x; ++x) {
        const int32_t id = v.brickId(x, y, z);
        const float lo = id < 0 ? v.info().background : v.brickMin(id);
        const float hi = id < 0 ? v.info().background : v.brickMax(id);
        if (!table.transparentOver(v.info().normalise(lo), v.info().normalise(hi))) ++visible;
      }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Empty-space skipping benchmark: BrickDda vs EmbreeBvh vs None"};
  int resolution = 256, width = 512, height = 512, repeats = 3, threads = int(tbb::info::default_concurrency());
  float step = 0.5f;
  std::string images;
  bool quick = false;
  app.add_option("--resolution", resolution, "voxels per axis")->check(CLI::Range(16, 1024));
  app.add_option("--width", width, "image width")->check(CLI::Range(16, 8192));
  app.add_option("--height", height, "image height")->check(CLI::Range(16, 8192));
  app.add_option("--repeats", repeats, "renders per mode (median)")->check(CLI::Range(1, 100));
  app.add_option("--threads", threads, "render threads")->check(CLI::Range(1, 1024));
  app.add_option("--step", step, "step in voxels")->check(CLI::Range(0.01, 4.0));
  app.add_option("--images", images, "write each case's frame as PREFIX<case>.png");
  app.add_flag("--quick", quick, "128^3 into 256x256, 1 repeat (a smoke run)");
  CLI11_PARSE(app, argc, argv);
  if (quick) {
    resolution = 128;
    width = height = 256;
    repeats = 1;
  }

  try {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    std::printf("volfarm bench_space_skipping: %d^3 -> %dx%d, azimuth 30 zenith 60 zoom 1, step %g voxel, "
                "trilinear, termination %g (the default), no shading, %d threads, median of %d (modes interleaved)\n\n",
                resolution, width, height, step, RenderSettings{}.earlyTermination, threads, repeats);
    auto ml = makeMarschnerLobb(resolution);
    auto shells = makeSphereShells(resolution, 1);
    const BrickVolumePtr mlVolume = ml->loadAll(0), shellVolume = shells->loadAll(0);
    const std::vector<Case> cases{
        {"ml-dense", "Marschner-Lobb, TF of examples/marschner-lobb.xml (dense: every brick holds data)", mlVolume,
         marschnerLobbTransfer()},
        {"shells-outer", "sphere shells, window [0.9, 1] alpha 0.05: the outer shell only", shellVolume,
         windowTransfer(0.9f, 1.0f, {0.94f, 0.63f, 0.19f}, 0.05f)},
        {"shells-inner", "sphere shells, window [0.2, 0.3] alpha 0.3: the innermost shell only", shellVolume,
         windowTransfer(0.2f, 0.3f, {0.19f, 0.38f, 0.75f}, 0.3f)},
    };

    struct Verdict {
      std::string name;
      std::string text;
    };
    std::vector<Verdict> verdicts;
    std::printf("%-13s %-10s %9s %9s %9s %12s %13s %13s %9s %12s\n", "case", "skipping", "s/frame", "min s", "rays",
                "samples", "bricks visit", "bricks skip", "early", "max|d| None");
    for (const Case& c : cases) {
      const Camera cam = makeCamera({30, 60, 1}, c.volume->info(), width, height);
      size_t occupied, visible, total;
      brickCensus(c, step, occupied, visible, total);
      std::printf("# %s: %s\n#   bricks: %zu total, %zu hold data, %zu not transparent under the TF (%.1f%%)\n",
                  c.name.c_str(), c.description.c_str(), total, occupied, visible,
                  100.0 * double(visible) / double(total));
      const std::vector<Measured> m = measure(c, cam, step, repeats);
      const Measured& none = m[2];
      for (const Measured& r : m) {
        std::printf("%-13s %-10s %9.3f %9.3f %9llu %12llu %13llu %13llu %9llu %12.3g\n", c.name.c_str(),
                    name(r.mode), r.median, r.min, static_cast<unsigned long long>(r.stats.rays),
                    static_cast<unsigned long long>(r.stats.samples),
                    static_cast<unsigned long long>(r.stats.bricksVisited),
                    static_cast<unsigned long long>(r.stats.bricksSkipped),
                    static_cast<unsigned long long>(r.stats.raysTerminatedEarly),
                    double(maxAbsDifference(r.image, none.image)));
        if (!images.empty() && r.mode == SpaceSkipping::BrickDda)
          writePng(images + c.name + ".png", toRGB8(r.image, {0, 0, 0}));
      }
      // Fastest by median; closer than 3% is within this machine's noise.
      const Measured& dda = m[0];
      const Measured& bvh = m[1];
      const Measured& best = *std::min_element(m.begin(), m.end(), [](const Measured& a, const Measured& b) {
        return a.median < b.median;
      });
      char text[256];
      std::snprintf(text, sizeof text, "fastest %s; EmbreeBvh / BrickDda = %.2f, None / BrickDda = %.2f%s",
                    name(best.mode), bvh.median / dda.median, none.median / dda.median,
                    std::abs(bvh.median / dda.median - 1.0) < 0.03 ? " (BVH vs DDA within 3%: a tie)" : "");
      verdicts.push_back({c.name, text});
    }
    std::printf("\n");
    for (const Verdict& v : verdicts) std::printf("%-13s %s\n", v.name.c_str(), v.text.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_space_skipping: %s\n", e.what());
    return 1;
  }
  return 0;
}
