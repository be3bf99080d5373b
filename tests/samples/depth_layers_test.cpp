// Depth layers and the codes of a sample set (farm/samples/depth_layers.h,
// map_coding.h): what the strips hold, and that the codes read back.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "farm/image/image_io.h"
#include "farm/samples/depth_layers.h"
#include "farm/samples/map_coding.h"
#include "tests/scratch_dir.h"

namespace farm {
namespace {

TEST(MapCoding, OpticalDepthCodeIsLogarithmicAndReadsBack) {
  const OpticalDepthCode c = kOpticalDepthCode;
  EXPECT_EQ(c.encode(0), 0);
  EXPECT_EQ(c.encode(-1), 0);
  EXPECT_EQ(c.encode(std::nan("")), 0);
  EXPECT_EQ(c.encode(c.tauMax), 255);
  EXPECT_EQ(c.encode(1e30), 255);
  EXPECT_EQ(c.encode(INFINITY), 255);
  // Every code reads back as itself, and a code's depth is within half a step of what it codes.
  for (int k = 0; k <= 255; ++k) EXPECT_EQ(c.encode(c.decode(k)), k) << k;
  const double step = std::log1p(c.tauMax / c.tau0) / 255;  // relative, above tau0
  for (double tau : {0.1, 1.0, 7.0, 50.0}) EXPECT_NEAR(c.decode(c.encode(tau)) / tau, 1.0, step) << tau;
}

TEST(MapCoding, OpacityScaleIsTheCrossingOfAGaussian) {
  // Li_1.5 against its series (1e6 terms) where it converges; zeta(1.5) at 1.
  for (double a : {0.05, 0.3, 0.5, 0.7, 0.9, 0.99}) {
    double sum = 0, p = 1;
    for (int k = 1; k < 1000000; ++k) sum += (p *= a) / (k * std::sqrt(double(k)));
    EXPECT_NEAR(polylog15(a), sum, 1e-9) << a;
  }
  EXPECT_NEAR(polylog15(1), 2.6123753486854883, 1e-12);
  EXPECT_EQ(polylog15(0), 0);
  EXPECT_DOUBLE_EQ(opacityScale(0.5, 0.5), 1);
  EXPECT_EQ(opacityScale(0, 0.5), 0);
  // Thin curves scale linearly; opaque peaks more than linearly.
  EXPECT_NEAR(opacityScale(0.001, 0.5) / (0.001 / polylog15(0.5)), 1.0, 1e-3);
  EXPECT_GT(opacityScale(1, 0.5), 2 * 1.0);
  // A ray crossing a Gaussian evenly: -ln(1 - alpha G) integrated over the
  // value, numerically, against the scale.
  const auto crossing = [](double a) {
    double s = 0;
    for (double u = -12; u < 12; u += 1e-4) s += -std::log1p(-a * std::exp(-u * u / 2)) * 1e-4;
    return s;
  };
  for (double a : {0.1, 0.5, 0.9, 0.999}) EXPECT_NEAR(opacityScale(a, 0.5), crossing(a) / crossing(0.5), 2e-3) << a;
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
    EXPECT_GE(r.normalised(t), 0.0f);
    EXPECT_LE(r.normalised(t), 1.0f);
  }
  EXPECT_EQ(r.normalised(-1), -1.0f);
  EXPECT_EQ(decodeDepth16(0), -1.0f);  // version 1: no crossing
  EXPECT_NEAR(decodeDepth16(32768), 0.5f, 1e-4);
}

TEST(DepthLayers, HolesAreFilledFromTheNearestPixels) {
  // 4 x 3: row 0 has values at x = 0 and 3, row 1 none, row 2 one at x = 2.
  std::vector<float> v = {0.1f, -1, -1, 0.4f, -1, -1, -1, -1, -1, -1, 0.8f, -1};
  fillHoles(v, 4, 3);
  const std::vector<float> want = {0.1f, 0.1f, 0.4f, 0.4f, 0.1f, 0.1f, 0.4f, 0.4f, 0.8f, 0.8f, 0.8f, 0.8f};
  EXPECT_EQ(v, want);
  std::vector<float> none(6, -1);
  fillHoles(none, 3, 2);
  EXPECT_EQ(none, std::vector<float>(6, 0.5f));
}

TEST(DepthLayers, StripsHoldEveryKindPerCurveAndWriteJpegs) {
  // 2 curves, 3 views of 4 x 2; view 1 gets layers, curve 1 has no material at pixel 0.
  LayerStrips s(2, 3, 4, 2);
  const DepthRange r{10, 20};
  std::vector<std::vector<MapLayer>> layers(2, std::vector<MapLayer>(8));
  for (MapLayer& m : layers[0]) m = {2, 0.5f, 12.5f, 17.5f, 0.2f, 0.4f};
  for (MapLayer& m : layers[1]) m = {1, 1, 15, -1, 0, 1};
  layers[1][0] = {};
  s.put(1, layers, r);
  const auto at = [&](LayerKind k, int curve, int x, int y) {
    const ImageRGB8& strip = s.strips(k).strips()[0];
    return int(strip.rgb[(size_t(y) * size_t(strip.width) + size_t(x)) * 3 + size_t(curve)]);
  };
  EXPECT_EQ(at(LayerKind::RunShare, 0, 4, 0), 64);   // 0.5 / 2 of the optical depth, view 1 starts at x = 4
  EXPECT_EQ(at(LayerKind::RunDepth, 0, 4, 0), 64);   // (12.5 - 10) / 10
  EXPECT_EQ(at(LayerKind::RestDepth, 0, 5, 1), 191);
  EXPECT_EQ(at(LayerKind::ColourUp, 0, 4, 0), 51);
  EXPECT_EQ(at(LayerKind::ColourDown, 0, 4, 0), 102);
  EXPECT_EQ(at(LayerKind::RunShare, 1, 4, 0), 0);    // no material: no share
  EXPECT_EQ(at(LayerKind::RunDepth, 1, 4, 0), 128);  // its depth filled from its neighbours (0.5)
  EXPECT_EQ(at(LayerKind::RestDepth, 1, 5, 0), 128); // no rest anywhere: 0.5
  EXPECT_EQ(at(LayerKind::RunDepth, 0, 3, 0), 0);    // view 0 untouched
  const std::string dir = farmtest::freshScratchFolder("layer_strips").string();
  int files = 0;
  EXPECT_GT(writeLayerStrips(dir, 3, 1, s, 90, files), 0u);
  EXPECT_EQ(files, 5);
  for (const char* kind : {"run-share", "run-depth", "rest-depth", "colour-up", "colour-down"}) {
    const std::string path = dir + "/t0003_ring1_" + kind + "_curves0-1.jpg";
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    EXPECT_EQ(decodeJpeg(path).width, 12);
  }
  EXPECT_THROW(s.put(0, std::vector<std::vector<MapLayer>>(3, std::vector<MapLayer>(8)), r), std::invalid_argument);
}

}  // namespace
}  // namespace farm
