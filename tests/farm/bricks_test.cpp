// Brick storage, empty-space skipping and ownership of samples by bricks.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "farm/render/frame_setup.h"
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

// Skipping changes the work, never the image.
TEST(SpaceSkipping, AllMethodsGiveTheSameImage) {
  auto v = makeSphereShells(64, 1)->loadAll(0);
  // Only the outer shell (value 1) is visible.
  const TransferTable tf = farmtest::constantTable({1, 0.8f, 0.6f}, 0.7f, 0.5, 0.9f);
  RenderSettings s;
  RenderStats none, dda, bvh;
  s.skipping = SpaceSkipping::None;
  const PartialImage a = farmtest::renderView(*v, tf, 25, 70, 64, s, &none);
  s.skipping = SpaceSkipping::BrickDda;
  const PartialImage b = farmtest::renderView(*v, tf, 25, 70, 64, s, &dda);
  s.skipping = SpaceSkipping::EmbreeBvh;
  const PartialImage c = farmtest::renderView(*v, tf, 25, 70, 64, s, &bvh);
  EXPECT_LT(maxAbsDifference(a, b), 1e-6);
  EXPECT_LT(maxAbsDifference(a, c), 1e-6);
  EXPECT_GT(farmtest::meanAlpha(a), 0.05);
  EXPECT_GT(dda.bricksSkipped, 0u);
  EXPECT_LT(dda.samples, none.samples);
  EXPECT_LT(bvh.samples, none.samples);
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
