// The orbit camera is well defined at the poles and continuous through them.
#include <gtest/gtest.h>

#include <cmath>

#include "farm/render/camera.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"

using namespace farm;

namespace {
void expectOrthonormal(const Camera& c) {
  EXPECT_NEAR(length(c.forward()), 1, 1e-5);
  EXPECT_NEAR(length(c.right()), 1, 1e-5);
  EXPECT_NEAR(length(c.up()), 1, 1e-5);
  EXPECT_NEAR(dot(c.forward(), c.right()), 0, 1e-5);
  EXPECT_NEAR(dot(c.forward(), c.up()), 0, 1e-5);
  EXPECT_NEAR(dot(c.right(), c.up()), 0, 1e-5);
  // Right-handed: right x up = -forward (looking down -forward... the eye looks along forward).
  EXPECT_NEAR(length(cross(c.right(), c.up()) + c.forward()), 0, 1e-5);
}
}  // namespace

TEST(Camera, FrameIsOrthonormalEverywhereIncludingThePoles) {
  const Bounds3f box{{-1, -1, -1}, {1, 1, 1}};
  for (float z : {0.0f, 1e-4f, 0.5f, 45.0f, 90.0f, 135.0f, 179.5f, 180.0f - 1e-4f, 180.0f})
    for (float a = 0; a < 360; a += 22.5f) {
      SCOPED_TRACE(testing::Message() << "zenith " << z << " azimuth " << a);
      const Camera c({a, z, 1}, box, 64, 64);
      expectOrthonormal(c);
      EXPECT_TRUE(std::isfinite(c.eye().x) && std::isfinite(c.eye().y) && std::isfinite(c.eye().z));
    }
}

TEST(Camera, ZenithZeroLooksDownAndZenith180LooksUp) {
  const Bounds3f box{{-1, -1, -1}, {1, 1, 1}};
  EXPECT_NEAR(Camera({0, 0, 1}, box, 8, 8).forward().z, -1, 1e-6);
  EXPECT_NEAR(Camera({0, 180, 1}, box, 8, 8).forward().z, 1, 1e-6);
  EXPECT_NEAR(Camera({0, 90, 1}, box, 8, 8).forward().x, -1, 1e-6);
}

TEST(Camera, FrameIsContinuousThroughThePoles) {
  const Bounds3f box{{-1, -1, -1}, {1, 1, 1}};
  for (float pole : {0.0f, 180.0f})
    for (float a : {0.0f, 77.0f, 300.0f}) {
      const Camera at({a, pole, 1}, box, 32, 32);
      for (float eps : {1e-3f, -1e-3f}) {
        if (pole + eps < 0 || pole + eps > 180) continue;
        const Camera near({a, pole + eps, 1}, box, 32, 32);
        EXPECT_LT(length(at.forward() - near.forward()), 1e-4);
        EXPECT_LT(length(at.up() - near.up()), 1e-4);
        EXPECT_LT(length(at.right() - near.right()), 1e-4);
      }
    }
}

TEST(Camera, ZoomOneFitsTheVolumeAndProjectionInvertsRays) {
  const Bounds3f box{{-2, -1, -0.5f}, {2, 1, 0.5f}};
  const Camera c({40, 70, 1}, box, 200, 100);
  const Rect2i r = c.screenRect(box);
  EXPECT_GE(r.x0, 0);
  EXPECT_GE(r.y0, 0);
  EXPECT_LE(r.x1, 200);
  EXPECT_LE(r.y1, 100);
  EXPECT_GT(r.area(), 0);
  for (int y : {0, 37, 99})
    for (int x : {0, 120, 199}) {
      const Ray ray = c.ray(x, y);
      float px, py;
      ASSERT_TRUE(c.project(ray.origin + ray.direction * 5.0f, px, py));
      EXPECT_NEAR(px, x + 0.5f, 1e-3);
      EXPECT_NEAR(py, y + 0.5f, 1e-3);
    }
}

// Images at the poles are finite, non-empty and continuous with their neighbours.
TEST(Camera, PoleImagesAreFiniteNonEmptyAndContinuous) {
  auto src = makeSphereShells(48, 1);
  auto vol = src->loadAll(0);
  const TransferTable tf = farmtest::gaussianTable(6, 0.04f, 0.6f, 0.5);
  RenderSettings s;
  for (float pole : {0.0f, 180.0f}) {
    const PartialImage at = farmtest::renderView(*vol, tf, 30, pole, 64, s);
    EXPECT_TRUE(farmtest::premultipliedValid(at));
    EXPECT_GT(farmtest::meanAlpha(at), 0.05);
    const float hair = pole == 0 ? 0.01f : 179.99f;
    const PartialImage near = farmtest::renderView(*vol, tf, 30, hair, 64, s);
    EXPECT_TRUE(farmtest::premultipliedValid(near));
    EXPECT_LT(farmtest::rmse(at, near), 0.01) << "a hair beside the pole must look the same";
    // And a small step further changes the image a little, not abruptly.
    const PartialImage further = farmtest::renderView(*vol, tf, 30, pole == 0 ? 2.0f : 178.0f, 64, s);
    EXPECT_LT(farmtest::rmse(at, further), 0.1);
  }
}

TEST(Camera, RollTurnsTheFrameAboutTheViewingDirection) {
  const Bounds3f box{{-1, -1, -1}, {1, 1, 1}};
  for (float z : {0.0f, 40.0f, 90.0f, 180.0f}) {
    const Camera upright({70, z, 1}, box, 32, 32);
    // Roll 0 is the spherical basis itself, bit for bit.
    const Camera zero({70, z, 1, 0}, box, 32, 32);
    EXPECT_EQ(zero.up().x, upright.up().x);
    EXPECT_EQ(zero.up().z, upright.up().z);
    EXPECT_EQ(zero.right().y, upright.right().y);
    // Positive roll banks right: up turns towards right, the picture counter-clockwise.
    const Camera rolled({70, z, 1, 90}, box, 32, 32);
    expectOrthonormal(rolled);
    EXPECT_LT(length(rolled.forward() - upright.forward()), 1e-6);
    EXPECT_LT(length(rolled.eye() - upright.eye()), 1e-5);
    EXPECT_LT(length(rolled.up() - upright.right()), 1e-6);
    EXPECT_LT(length(rolled.right() + upright.up()), 1e-6);
    const Camera half({70, z, 1, -180}, box, 32, 32);
    EXPECT_LT(length(half.up() + upright.up()), 1e-6);
  }
}

TEST(Camera, AzimuthsAWholeTurnApartBuildOneCamera) {
  const Bounds3f box{{-1, -2, -1}, {1, 2, 3}};
  for (float z : {0.0f, 35.0f, 180.0f}) {
    const Camera a({0, z, 1.2f}, box, 16, 16), b({360, z, 1.2f}, box, 16, 16), c({-330, z, 1.2f}, box, 16, 16),
        d({30, z, 1.2f}, box, 16, 16);
    for (const Vec3f& v : {a.eye() - b.eye(), a.forward() - b.forward(), a.up() - b.up(), a.right() - b.right()})
      EXPECT_EQ(length(v), 0.0f) << "zenith " << z;
    EXPECT_EQ(length(c.eye() - d.eye()), 0.0f);
    EXPECT_EQ(length(c.up() - d.up()), 0.0f);
  }
}

// A quarter roll of a square frame sends pixel (x, y) of the upright image
// to (N-1-y, x): the image turns counter-clockwise.
TEST(Camera, QuarterRollRendersTheUprightImageTurned) {
  auto src = makeMarschnerLobb(40);
  auto vol = src->loadAll(0);
  const TransferTable tf = farmtest::gaussianTable(6, 0.05f, 0.5f, 0.5);
  const int n = 48;
  RenderStats stats;
  RenderSettings s;
  const PartialImage upright = render({vol.get()}, Camera({30, 60, 1.3f}, vol->info().worldBounds(), n, n), tf, s, stats);
  const PartialImage rolled = render({vol.get()}, Camera({30, 60, 1.3f, 90}, vol->info().worldBounds(), n, n), tf, s, stats);
  double diff = 0, against = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      diff += std::abs(rolled.get(x, y).a - upright.get(n - 1 - y, x).a);
      against += std::abs(rolled.get(x, y).a - upright.get(x, y).a);
    }
  diff /= n * n;
  against /= n * n;
  EXPECT_GT(farmtest::meanAlpha(upright), 0.05);
  EXPECT_LT(diff, 0.002) << "the same rays, rounded differently";
  EXPECT_GT(against, 20 * diff) << "and not the unturned image";
}
