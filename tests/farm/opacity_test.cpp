// Opacity correction: converges as the step halves; tiny steps stay exact.
#include <gtest/gtest.h>

#include <cmath>

#include "farm/render/frame_setup.h"
#include "farm/render/raycaster_simd.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"

using namespace farm;

TEST(OpacityCorrection, FormulaIsExactForTinyStepsAndOpaqueVoxels) {
  EXPECT_EQ(TransferTable::correctOpacity(1.0, 1e-3), 1.0);
  EXPECT_EQ(TransferTable::correctOpacity(0.0, 0.5), 0.0);
  EXPECT_NEAR(TransferTable::correctOpacity(0.5, 1.0), 0.5, 1e-15);
  // 1 - (1 - a)^dt ~ -dt ln(1 - a) for small dt, with full relative precision.
  const double a = 0.3, dt = 1e-6;
  EXPECT_NEAR(TransferTable::correctOpacity(a, dt) / (-dt * std::log1p(-a)), 1.0, 1e-6);
  const double nearlyOpaque = 1.0 - 1e-12;
  const double c = TransferTable::correctOpacity(nearlyOpaque, 0.001);
  EXPECT_TRUE(std::isfinite(c));
  EXPECT_LE(c, 1.0);
  EXPECT_GT(c, 0.0);
}

TEST(OpacityCorrection, HalvingTheStepConvergesMonotonically) {
  auto src = makeMarschnerLobb(40);
  auto vol = src->loadAll(0);
  RenderSettings s;
  s.earlyTermination = 1.0f;
  const auto tableFor = [](double step) { return farmtest::gaussianTable(6, 0.04f, 0.5f, step); };
  const PartialImage reference = farmtest::renderView(*vol, tableFor(1.0 / 64), 30, 60, 48, s);
  double previous = 1e9;
  for (double step : {2.0, 1.0, 0.5, 0.25, 0.125}) {
    const PartialImage img = farmtest::renderView(*vol, tableFor(step), 30, 60, 48, s);
    const double e = farmtest::rmse(img, reference);
    SCOPED_TRACE(testing::Message() << "step " << step << " rmse " << e);
    EXPECT_TRUE(farmtest::premultipliedValid(img));
    EXPECT_LT(e, previous);
    previous = e;
  }
  EXPECT_LT(previous, 5e-3);
}

// A homogeneous slab: transmittance exp(L ln(1 - a)) for a path of L voxels.
TEST(OpacityCorrection, TinyStepMatchesTheAnalyticSlabTransmittance) {
  const int n = 17;  // path through the centre from the north pole: 17 voxels (each one voxel thick)
  auto vol = farmtest::volumeOf(n, [](int, int, int) { return 0.5f; });
  for (float alpha : {0.05f, 0.3f, 0.9f, 0.999f}) {
    const double step = 1e-3;
    const TransferTable tf = farmtest::constantTable({1, 1, 1}, alpha, step);
    RenderSettings s;
    s.earlyTermination = 1.0f;
    const PartialImage img = farmtest::renderView(*vol, tf, 0, 0, 9, s);
    ASSERT_TRUE(farmtest::premultipliedValid(img));
    const RGBA c = img.get(4, 4);  // the centre ray runs along -z through the whole volume
    // Segments of dt tile the path of n voxels exactly (the last one shorter).
    const double expected = 1.0 - std::pow(1.0 - alpha, double(n));
    SCOPED_TRACE(testing::Message() << "alpha " << alpha);
    EXPECT_NEAR(c.a, expected, 2e-4);
    EXPECT_LE(c.a, 1.0f);
    EXPECT_NEAR(c.r, c.a, 1e-5);  // white: colour equals alpha
  }
}

// The colour is summed in float (ColorModel::Ray), the transmittance in double:
// over 16 513 steps of a thin coloured slab the colour stays the transfer
// function's colour times the double opacity, on the scalar path and in packets.
TEST(OpacityCorrection, ColourSummedInFloatKeepsItsRatioToOpacityOverManySteps) {
  const int n = 129;  // the centre ray's path, voxels
  auto vol = farmtest::volumeOf(n, [](int, int, int) { return 0.5f; });
  const farm::Color colour{0.3f, 0.6f, 0.9f};
  const double step = 1.0 / 128;
  const TransferTable tf = farmtest::constantTable(colour, 0.01f, step);
  for (bool simd : {false, true}) {
    RenderSettings s;
    s.earlyTermination = 1.0f;
    s.marcher = simd ? "" : "scalar";
    RenderStats st;
    const PartialImage img = farmtest::renderView(*vol, tf, 0, 0, 9, s, &st);
    ASSERT_TRUE(farmtest::premultipliedValid(img));
    SCOPED_TRACE(testing::Message() << (simd ? "packets" : "scalar"));
    EXPECT_GT(st.samples, uint64_t(n) * 128);  // the centre ray alone
    // The path asked for ran (packets need a SIMD target on this CPU).
    EXPECT_EQ(st.packetRays, simd && !farm::simd::targets().empty() ? st.rays : 0u);
    const RGBA c = img.get(4, 4);
    EXPECT_NEAR(c.a, 1.0 - std::pow(0.99, double(n)), 2e-4);
    EXPECT_NEAR(c.r / c.a, colour.r, 2e-5);
    EXPECT_NEAR(c.g / c.a, colour.g, 2e-5);
    EXPECT_NEAR(c.b / c.a, colour.b, 2e-5);
  }
}

// The depth layers of a homogeneous slab, against what it is: one run from
// the entry to the exit (every piece above the run's opacity), at its middle;
// optical depth n * -ln(1 - a); nothing else. A transparent volume has none.
TEST(MapLayers, OfAHomogeneousSlabAreItsMiddleAndItsOpticalDepth) {
  const int n = 33;
  auto vol = farmtest::volumeOf(n, [](int, int, int) { return 0.5f; });
  const double alpha = 0.1, step = 0.01;
  const TransferTable tf = farmtest::constantTable({1, 1, 1}, float(alpha), step);
  RenderSettings s;
  s.step = float(step);
  s.earlyTermination = 1;  // the whole ray
  RenderStats st;
  const Camera cam = makeCamera({0, 0, 1}, vol->info(), 9, 9);  // centre ray straight down -z
  MapLayers layers;
  layers.nodes = {0.5f};
  layers.nodeScale = 2;
  layers.runOpacity = TransferTable::correctOpacity(1.0 / 255, step);
  const PartialImage img = renderMaps({vol.get()}, cam, {tf}, s, {{0, 0, 0}, vol->brickGrid()}, st, &layers).front();
  const Rect2i r = img.rect();
  ASSERT_TRUE(r.x0 <= 4 && r.x1 > 4 && r.y0 <= 4 && r.y1 > 4);
  const MapLayer& l = layers.pixels[0][size_t(4 - r.y0) * r.width() + (4 - r.x0)];
  const float entry = length(cam.eye()) - float(n) / 2;  // the top face, unit spacing
  EXPECT_NEAR(l.tau, -double(n) * std::log(1.0 - alpha), 1e-3 * l.tau);
  EXPECT_EQ(l.runTau, l.tau) << "one run through the whole slab";
  EXPECT_NEAR(l.runDepth, entry + float(n) / 2, 0.02);
  EXPECT_EQ(l.restDepth, -1.0f) << "no piece outside the run";
  EXPECT_EQ(l.up, 0.0f) << "every value at the node";
  EXPECT_EQ(l.down, 0.0f);
  // A transparent volume has no layers.
  const TransferTable clear = farmtest::constantTable({1, 1, 1}, 0.0f, step);
  renderMaps({vol.get()}, cam, {clear}, s, {{0, 0, 0}, vol->brickGrid()}, st, &layers);
  for (const MapLayer& m : layers.pixels[0]) {
    EXPECT_EQ(m.tau, 0.0f);
    EXPECT_EQ(m.runDepth, -1.0f);
  }
}
