// Brick storage, empty-space skipping and ownership of samples by bricks.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "farm/render/frame_setup.h"
#include "farm/render/volume_sampler.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"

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
