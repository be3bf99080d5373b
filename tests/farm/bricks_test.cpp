// Brick storage, empty-space skipping and ownership of samples by bricks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "farm/render/frame_setup.h"
#include "farm/render/raycaster_simd.h"
#include "farm/render/volume_sampler.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"
#include "tests/brick_compare.h"

using namespace farm;

namespace {
float field(int i, int j, int k) { return std::sin(0.3f * i) * std::cos(0.21f * j) + 0.05f * k; }
}  // namespace

TEST(BrickVolume, StoresEveryVoxelAndItsPadding) {
  const int n = 37;  // not a multiple of the brick size
  auto v = farmtest::volumeOf(n, field, -1, 3);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) ASSERT_EQ(v->voxel({i, j, k}), field(i, j, k)) << i << "," << j << "," << k;
  // Trilinear from one padded brick equals trilinear of the voxels themselves.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0, float(n - 1) - 1e-3f);
  const TrilinearSampler s{v.get()};
  for (int t = 0; t < 2000; ++t) {
    const Vec3f p{u(rng), u(rng), u(rng)};
    const int x = int(p.x), y = int(p.y), z = int(p.z);
    const float fx = p.x - x, fy = p.y - y, fz = p.z - z;
    auto f = [&](int a, int b, int c) { return field(x + a, y + b, z + c); };
    const float expect = (1 - fz) * ((1 - fy) * ((1 - fx) * f(0, 0, 0) + fx * f(1, 0, 0)) + fy * ((1 - fx) * f(0, 1, 0) + fx * f(1, 1, 0))) +
                         fz * ((1 - fy) * ((1 - fx) * f(0, 0, 1) + fx * f(1, 0, 1)) + fy * ((1 - fx) * f(0, 1, 1) + fx * f(1, 1, 1)));
    ASSERT_NEAR(s.anywhere(p), expect, 1e-5);
  }
}

TEST(BrickVolume, EmptySpaceStaysSparseAndRangesCoverThePadding) {
  auto src = makeSphereShells(64, 1);
  auto v = src->loadAll(0);
  const size_t all = size_t(v->brickGrid().volume());
  EXPECT_LT(v->storedBricks(), all) << "background bricks are not stored";
  EXPECT_GT(v->storedBricks(), 0u);
  for (size_t id = 0; id < v->storedBricks(); ++id) {
    const float* d = v->brickData(int32_t(id));
    for (int i = 0; i < kPaddedVoxels; ++i) {
      ASSERT_GE(d[i], v->brickMin(int32_t(id)));
      ASSERT_LE(d[i], v->brickMax(int32_t(id)));
    }
  }
}

TEST(BrickVolume, RegionLoadHoldsOnlyThatRegion) {
  auto src = makeMarschnerLobb(64);
  auto all = src->loadAll(0);
  const Bounds3i half{{0, 0, 0}, {33, 64, 64}};
  auto part = src->load(0, half);
  EXPECT_LT(part->memoryBytes(), all->memoryBytes() * 0.7);
  EXPECT_EQ(part->voxel({10, 20, 30}), all->voxel({10, 20, 30}));
  EXPECT_EQ(part->voxel({32, 5, 5}), all->voxel({32, 5, 5}));
}

namespace {

// The per-voxel way, for reference: setVoxel for every voxel of the region.
std::shared_ptr<BrickVolume> perVoxel(const VolumeInfo& info, const Bounds3i& region,
                                      const std::function<float(int, int, int)>& f) {
  auto v = std::make_shared<BrickVolume>(info, region);
  const Bounds3i r = v->loaded();
  for (int k = r.lo.z; k < r.hi.z; ++k)
    for (int j = r.lo.y; j < r.hi.y; ++j)
      for (int i = r.lo.x; i < r.hi.x; ++i) v->setVoxel({i, j, k}, f(i, j, k));
  v->finalize();
  return v;
}

double at(int i, int n, double lo, double hi) { return lo + (hi - lo) * double(i) / double(n - 1); }

}  // namespace

// fill() writes whole bricks in parallel; it must equal setVoxel one voxel at
// a time, padding, ranges, sparsity and NaN counting included.
TEST(BrickVolume, WholeBrickFillEqualsPerVoxelWrites) {
  const int n = 37;
  VolumeInfo info;
  info.dims = {n, n - 6, n + 4};
  for (const float bg : {0.0f, 0.25f}) {
    info.background = bg;
    // Sparse (a ball), exact background values, -0, NaN and Inf.
    const auto f = [bg](int i, int j, int k) -> float {
      const int r2 = (i - 18) * (i - 18) + (j - 15) * (j - 15) + (k - 20) * (k - 20);
      if (r2 > 144) return bg;
      if ((i * 7 + j * 3 + k) % 53 == 0) return std::numeric_limits<float>::quiet_NaN();
      if ((i + j * 5 + k * 11) % 61 == 0) return -std::numeric_limits<float>::infinity();
      if ((i + j + k) % 9 == 0) return bg;
      if ((i + j + k) % 13 == 0) return -0.0f;
      return field(i, j, k);
    };
    for (const Bounds3i region : {info.voxelBounds(), Bounds3i{{3, 5, 9}, {30, 22, 33}}, Bounds3i{{16, 0, 0}, {37, 31, 41}}}) {
      auto fast = std::make_shared<BrickVolume>(info, region);
      fast->fill(f);
      fast->finalize();
      farmtest::expectSameBricks(*fast, *perVoxel(info, region, f), "region " + region.toString());
      EXPECT_GT(fast->nonFiniteVoxels(), 0u);
    }
  }
}

// The generators tabulate their terms; their voxels equal the closed forms bit for bit.
TEST(Generators, TabulatedFieldsEqualTheClosedFormsVoxelForVoxel) {
  const int n = 29;
  const Bounds3i part{{5, 0, 11}, {29, 17, 29}};
  {
    const auto src = makeMarschnerLobb(n);
    for (const Bounds3i region : {src->info().voxelBounds(), part})
      farmtest::expectSameBricks(*src->load(0, region), *perVoxel(src->info(), region, [&](int i, int j, int k) {
        return float(MarschnerLobb::value(at(i, n, -1, 1), at(j, n, -1, 1), at(k, n, -1, 1)));
      }), "marschner-lobb " + region.toString());
  }
  {
    const auto src = makeTaylorGreen(n, 3);
    for (int step = 0; step < 3; ++step)
      for (const Bounds3i region : {src->info().voxelBounds(), part})
        farmtest::expectSameBricks(*src->load(step, region), *perVoxel(src->info(), region, [&](int i, int j, int k) {
          const double p = 2 * 3.14159265358979323846;
          return float(TaylorGreen::value(at(i, n, 0, p), at(j, n, 0, p), at(k, n, 0, p), step * TaylorGreen::kStepTime));
        }), "taylor-green step " + std::to_string(step) + " " + region.toString());
  }
  {
    const auto src = makeSphereShells(n, 4);
    for (int step = 0; step < 4; ++step)
      for (const Bounds3i region : {src->info().voxelBounds(), part})
        farmtest::expectSameBricks(*src->load(step, region), *perVoxel(src->info(), region, [&](int i, int j, int k) {
          return float(SphereShells::value(at(i, n, -1, 1), at(j, n, -1, 1), at(k, n, -1, 1), step, 4));
        }), "sphere-shells step " + std::to_string(step) + " " + region.toString());
  }
}

// A view rendered under each skipping method: none, the brick DDA, the Embree BVH.
struct SkippingRuns {
  PartialImage none, dda, bvh;
  RenderStats noneStats, ddaStats, bvhStats;
};
SkippingRuns underEachSkipping(const BrickVolume& v, const TransferTable& tf, RenderSettings s) {
  SkippingRuns r;
  s.skipping = SpaceSkipping::None;
  r.none = farmtest::renderView(v, tf, 25, 70, 64, s, &r.noneStats);
  s.skipping = SpaceSkipping::BrickDda;
  r.dda = farmtest::renderView(v, tf, 25, 70, 64, s, &r.ddaStats);
  s.skipping = SpaceSkipping::EmbreeBvh;
  r.bvh = farmtest::renderView(v, tf, 25, 70, 64, s, &r.bvhStats);
  return r;
}

// Skipping changes the work, never the image.
TEST(SpaceSkipping, AllMethodsGiveTheSameImage) {
  auto v = makeSphereShells(64, 1)->loadAll(0);
  // Only the outer shell (value 1) is visible.
  const TransferTable tf = farmtest::constantTable({1, 0.8f, 0.6f}, 0.7f, 0.5, 0.9f);
  const SkippingRuns r = underEachSkipping(*v, tf, RenderSettings{});
  EXPECT_LT(maxAbsDifference(r.none, r.dda), 1e-6);
  EXPECT_LT(maxAbsDifference(r.none, r.bvh), 1e-6);
  EXPECT_GT(farmtest::meanAlpha(r.none), 0.05);
  EXPECT_GT(r.ddaStats.bricksSkipped, 0u);
  EXPECT_LT(r.ddaStats.samples, r.noneStats.samples);
  EXPECT_LT(r.bvhStats.samples, r.noneStats.samples);
}

// Every marcher this CPU runs: the scalar reference first.
std::vector<std::string> everyMarcher() {
  std::vector<std::string> m{"scalar"};
  for (const std::string& t : simd::targets()) m.push_back(t);
  return m;
}

// A jump over a transparent brick costs a lane one or two steps (the piece
// that enters it and, at most, one re-examined before its exit), not the
// brick's pieces: the lane steps stay within samples + 2 per brick skipped
// (+ per ray the piece a terminated ray drops and a run's zero-length ends).
// The count without skipping is the independent one: there every piece is
// sampled. A lost jump (the bug c425945 fixed) changed no image and no sample count,
// only these steps.
TEST(SpaceSkipping, AJumpOverATransparentBrickCostsOneOrTwoSteps) {
  auto v = makeSphereShells(64, 1)->loadAll(0);
  for (const bool pre : {false, true})
    for (const float step : {0.5f, 1.0f}) {
      TransferTable tf = farmtest::constantTable({1, 0.8f, 0.6f}, 0.3f, step, 0.9f);  // the outer shell only
      if (pre) tf.preIntegrate();
      for (const std::string& m : everyMarcher()) {
        SCOPED_TRACE(std::string(pre ? "pre-integrated" : "point") + " step " + std::to_string(step) + " " + m);
        RenderSettings s;
        s.marcher = m;
        s.classification = pre ? Classification::PreIntegrated : Classification::Point;
        RenderStats none, dda;
        s.skipping = SpaceSkipping::None;
        farmtest::renderView(*v, tf, 25, 70, 64, s, &none);
        s.skipping = SpaceSkipping::BrickDda;
        farmtest::renderView(*v, tf, 25, 70, 64, s, &dda);
        const uint64_t noneSteps = none.laneSteps, ddaSteps = dda.laneSteps;
        EXPECT_GE(noneSteps, none.samples);
        EXPECT_LE(noneSteps, none.samples + 3 * none.rays) << "without skipping every step samples";
        EXPECT_GT(dda.bricksSkipped, dda.rays) << "the scene has transparent bricks to jump";
        EXPECT_LE(ddaSteps, dda.samples + 2 * dda.bricksSkipped + 3 * dda.rays);
        // What the jumps save: most of the steps of the skipped bricks.
        EXPECT_LT(double(ddaSteps - dda.samples), 0.5 * double(noneSteps - dda.samples));
      }
    }
}

// Pre-integrated skipping stays exact with the reach of a piece's ends (up to
// half a step beyond its midpoint's brick, march::transparentBrickOf): the
// same image as without skipping, at steps whose reach is 1, 2 and 3 voxels;
// and at step 0.5 it samples at most 1.5x what point classification does
// (1.24x: the piece's reach on each side of the shell; the 3 x 3 x 3 hull of
// bricks alone, which pre-integration skipped by before, leaves a brick's
// width there: 2.1x point in the same view as a job, main's farm-render).
TEST(SpaceSkipping, PreIntegratedSkippingGivesTheSameImage) {
  auto v = makeSphereShells(61, 1)->loadAll(0);  // partial bricks at the + faces
  for (const float step : {0.5f, 2.5f, 5.0f}) {
    SCOPED_TRACE("step " + std::to_string(step));
    TransferTable tf = farmtest::constantTable({1, 0.8f, 0.6f}, 0.4f, step, 0.9f);
    tf.preIntegrate();
    for (const std::string& m : everyMarcher()) {
      SCOPED_TRACE(m);
      RenderSettings s;
      s.marcher = m;
      const SkippingRuns point = underEachSkipping(*v, tf, s);
      s.classification = Classification::PreIntegrated;
      const SkippingRuns r = underEachSkipping(*v, tf, s);
      EXPECT_EQ(maxAbsDifference(r.none, r.dda), 0.0f);
      EXPECT_EQ(maxAbsDifference(r.none, r.bvh), 0.0f);
      EXPECT_GT(farmtest::meanAlpha(r.none), 0.05);
      EXPECT_GT(r.ddaStats.bricksSkipped, 0u);
      EXPECT_LT(r.ddaStats.samples, r.noneStats.samples);
      if (step == 0.5f) {
        EXPECT_LT(double(r.ddaStats.samples), 1.5 * double(point.ddaStats.samples));
        std::printf("  step 0.5, %s: pre-integrated %llu samples, point %llu\n", m.c_str(),
                    (unsigned long long)r.ddaStats.samples, (unsigned long long)point.ddaStats.samples);
      }
    }
  }
}

// A render that asks for whole-brick reach (RenderSettings::wholeBrickReach,
// the accuracy estimate's small renders) skips a pre-integrated piece by the
// ranges of its brick's 3 x 3 x 3 hull: the image of no skipping at steps of
// reach 1 and 2, from no reach table but the hull's, however many reaches its
// steps have (the reach's skipping builds one per reach: 40-65 ms a rank on
// Taylor-Green 256^3); more samples than the reach's skipping, fewer than none.
TEST(SpaceSkipping, WholeBrickReachGivesTheSameImageFromTheHullsTableAlone) {
  auto v = makeSphereShells(61, 1)->loadAll(0);
  const size_t table = 2 * size_t(v->brickGrid().volume()) * sizeof(float);  // one reach's
  const size_t before = v->memoryBytes();
  std::vector<uint64_t> hullSamples;
  for (const float step : {0.5f, 2.5f}) {
    SCOPED_TRACE("step " + std::to_string(step));
    TransferTable tf = farmtest::constantTable({1, 0.8f, 0.6f}, 0.4f, step, 0.9f);
    tf.preIntegrate();
    RenderSettings s;
    s.classification = Classification::PreIntegrated;
    s.wholeBrickReach = true;
    RenderStats hull, none;
    const PartialImage a = farmtest::renderView(*v, tf, 25, 70, 64, s, &hull);
    s.skipping = SpaceSkipping::None;
    const PartialImage b = farmtest::renderView(*v, tf, 25, 70, 64, s, &none);
    EXPECT_EQ(maxAbsDifference(a, b), 0.0f);
    EXPECT_GT(farmtest::meanAlpha(a), 0.05);
    EXPECT_GT(hull.bricksSkipped, 0u);
    EXPECT_LT(hull.samples, none.samples);
    hullSamples.push_back(hull.samples);
  }
  EXPECT_EQ(v->memoryBytes(), before + table);  // the hull's table alone
  // The reach's own skipping: the same image, fewer samples, a table of its own.
  TransferTable tf = farmtest::constantTable({1, 0.8f, 0.6f}, 0.4f, 0.5f, 0.9f);
  tf.preIntegrate();
  RenderSettings s;
  s.classification = Classification::PreIntegrated;
  RenderStats reach, hull;
  const PartialImage a = farmtest::renderView(*v, tf, 25, 70, 64, s, &reach);
  s.wholeBrickReach = true;
  const PartialImage b = farmtest::renderView(*v, tf, 25, 70, 64, s, &hull);
  EXPECT_EQ(maxAbsDifference(a, b), 0.0f);
  EXPECT_EQ(hull.samples, hullSamples.front());
  EXPECT_LT(reach.samples, hull.samples);
  EXPECT_EQ(v->memoryBytes(), before + 2 * table);
}

// The reach's range holds every voxel within `reach` of the brick's cells
// (what its pieces' ends read), no more inside the volume, and lies within
// the range over the brick and its 26 neighbours, which it is at a reach of
// a brick.
TEST(BrickVolume, ReachRangeHoldsWhatAPieceCanReach) {
  const int n = 37;  // partial bricks at the + faces
  auto v = farmtest::volumeOf(n, [](int i, int j, int k) { return i > 20 && j < 9 ? 2.0f : field(i, j, k); }, -1, 3);
  const Vec3i g = v->brickGrid();
  const float bg = v->info().background;
  // Each reach's table is made once, on first use, and kept.
  const size_t before = v->memoryBytes();
  float l0, h0;
  v->reachRange({0, 0, 0}, 2, l0, h0);
  EXPECT_EQ(v->memoryBytes(), before + 2 * size_t(g.volume()) * sizeof(float));
  v->reachRange({1, 1, 1}, 2, l0, h0);
  EXPECT_EQ(v->memoryBytes(), before + 2 * size_t(g.volume()) * sizeof(float));
  for (const int reach : {1, 2, 5, 8})
    for (int z = 0; z < g.z; ++z)
      for (int y = 0; y < g.y; ++y)
        for (int x = 0; x < g.x; ++x) {
          const Vec3i b{x, y, z};
          SCOPED_TRACE("reach " + std::to_string(reach) + " brick " + std::to_string(x) + "," + std::to_string(y) + "," +
                       std::to_string(z));
          float lo, hi;
          v->reachRange(b, reach, lo, hi);
          // The hull: every brick's range over the 3 x 3 x 3 cells of the grid.
          float hullLo = std::numeric_limits<float>::infinity(), hullHi = -hullLo;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const Vec3i c{x + dx, y + dy, z + dz};
                if (c.x < 0 || c.y < 0 || c.z < 0 || c.x >= g.x || c.y >= g.y || c.z >= g.z) continue;
                const int32_t id = v->brickId(c);
                hullLo = std::min(hullLo, id < 0 ? bg : v->brickMin(id));
                hullHi = std::max(hullHi, id < 0 ? bg : v->brickMax(id));
              }
          EXPECT_GE(lo, hullLo);
          EXPECT_LE(hi, hullHi);
          if (reach == kBrickSize) {
            EXPECT_EQ(lo, hullLo);
            EXPECT_EQ(hi, hullHi);
          }
          float vlo = std::numeric_limits<float>::infinity(), vhi = -vlo;
          for (int k = std::max(0, 8 * z - reach); k <= std::min(n - 1, 8 * z + 8 + reach); ++k)
            for (int j = std::max(0, 8 * y - reach); j <= std::min(n - 1, 8 * y + 8 + reach); ++j)
              for (int i = std::max(0, 8 * x - reach); i <= std::min(n - 1, 8 * x + 8 + reach); ++i)
                vlo = std::min(vlo, v->voxel({i, j, k})), vhi = std::max(vhi, v->voxel({i, j, k}));
          ASSERT_LE(lo, vlo);
          ASSERT_GE(hi, vhi);
          if (reach == 1 && x > 0 && y > 0 && z > 0 && x + 1 < g.x && y + 1 < g.y && z + 1 < g.z) {
            // Inside the volume the reach's range is what the voxels hold, no more.
            EXPECT_EQ(lo, vlo);
            EXPECT_EQ(hi, vhi);
          }
        }
}

// Two renderers owning the two halves of the brick grid take disjoint sample
// sets of the same global ray grid: composited in depth order they give the
// whole image, also for a view straight along the split plane.
TEST(BrickOwnership, HalvesCompositeToTheWholeImage) {
  auto v = makeMarschnerLobb(64)->loadAll(0);
  const TransferTable tf = farmtest::gaussianTable(6, 0.04f, 0.5f, 0.5);
  const Vec3i g = v->brickGrid();
  const Bounds3i left{{0, 0, 0}, {g.x / 2, g.y, g.z}}, right{{g.x / 2, 0, 0}, g};
  for (float termination : {1.0f, 0.99f})
  for (float azimuth : {0.0f, 90.0f, 30.0f, 200.0f})
    for (float zenith : {0.0f, 60.0f, 90.0f}) {
      RenderSettings s;
      s.earlyTermination = termination;
      RenderStats st;
      const Camera cam = makeCamera({azimuth, zenith, 1}, v->info(), 64, 64);
      const PartialImage whole = render({v.get()}, cam, tf, s, st);
      PartialImage l = renderPartial({v.get()}, cam, tf, s, left, st);
      PartialImage r = renderPartial({v.get()}, cam, tf, s, right, st);
      // The eye's side of the plane x = split is in front.
      const float splitWorld = v->info().voxelZeroWorld().x + float(g.x / 2 * kBrickSize) * v->info().spacing.x;
      const bool leftFirst = cam.eye().x < splitWorld;
      PartialImage front = leftFirst ? l : r;
      front.compositeOver(leftFirst ? r : l);
      SCOPED_TRACE(testing::Message() << "azimuth " << azimuth << " zenith " << zenith << " termination " << termination);
      // Exact up to float rounding without early termination. With it, the back
      // half cannot know the front's opacity and stops later: the difference is
      // bounded by 1 - termination (docs/rendering.md).
      const float bound = termination == 1.0f ? 1e-5f : (1.0f - termination) + 1e-5f;
      EXPECT_LE(maxAbsDifference(front.cropped({0, 0, 64, 64}), whole), bound);
    }
}
