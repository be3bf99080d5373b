// Depth layers: the encoding and the strips (the depth itself comes from the
// ray caster once it reports it).
#include <gtest/gtest.h>

#include <filesystem>

#include "farm/samples/depth_layers.h"
#include "tests/scratch_dir.h"

namespace farm {
namespace {

TEST(DepthLayers, EncodingKeepsZeroForNoCrossingAndOrdersDepths) {
  const DepthRange r{10, 20};
  EXPECT_EQ(encodeDepth(-1, r), 0);
  EXPECT_EQ(encodeDepth(std::nanf(""), r), 0);
  EXPECT_EQ(encodeDepth(10, r), 1);
  EXPECT_EQ(encodeDepth(20, r), 65535);
  EXPECT_EQ(encodeDepth(5, r), 1);       // clamped to near
  EXPECT_EQ(encodeDepth(25, r), 65535);  // clamped to far
  EXPECT_LT(encodeDepth(12, r), encodeDepth(12.001f, r));
  EXPECT_NEAR(decodeDepth(encodeDepth(15, r)), 0.5f, 1e-4);
  EXPECT_EQ(decodeDepth(0), -1.0f);
}

TEST(DepthLayers, RangeIsTheBoundingSphereSeenFromTheEye) {
  const Bounds3f world{{-1, -1, -1}, {1, 1, 1}};
  const Camera cam({30, 60, 1}, world, 32, 32);
  const DepthRange r = depthRangeOf(cam, world);
  const float d = length(cam.eye()), radius = std::sqrt(3.0f);
  EXPECT_NEAR(r.near, d - radius, 1e-4);
  EXPECT_NEAR(r.far, d + radius, 1e-4);
  // Every corner of the box lies between them.
  for (int c = 0; c < 8; ++c) {
    const Vec3f p{c & 1 ? 1.f : -1.f, c & 2 ? 1.f : -1.f, c & 4 ? 1.f : -1.f};
    const float t = length(p - cam.eye());
    EXPECT_GE(t, r.near - 1e-4);
    EXPECT_LE(t, r.far + 1e-4);
  }
}

TEST(DepthLayers, StripsPlaceViewsSideBySideAndWritePngs) {
  DepthStrips s(2, 3, 4, 2);
  const DepthRange r{0, 1};
  s.put(1, 1, std::vector<float>(8, 0.5f), r);
  EXPECT_EQ(s.width(), 12);
  EXPECT_EQ(s.strip(1)[4], encodeDepth(0.5f, r));   // view 1 starts at x = 4
  EXPECT_EQ(s.strip(1)[3], 0);                      // view 0 untouched
  EXPECT_EQ(s.strip(0)[4], 0);                      // curve 0 untouched
  const std::string dir = farmtest::freshScratchFolder("depth_strips").string();
  EXPECT_GT(writeDepthStrips(dir, 3, 1, s), 0u);
  EXPECT_TRUE(std::filesystem::exists(dir + "/t0003_ring1_depth_curve0.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/t0003_ring1_depth_curve1.png"));
  EXPECT_THROW(s.put(0, 2, std::vector<float>(8, 0.5f), r), std::out_of_range);
}

}  // namespace
}  // namespace farm
