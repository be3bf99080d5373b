// Pre-integrated classification and the one-pass opacity maps (issue 10):
// the tables integrate what they claim, pre-integration converges to the same
// picture as fine point sampling and beats point sampling at equal step on a
// sharp transfer function, and N maps in one pass equal N single renders.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "farm/render/frame_setup.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"

using namespace farm;

namespace {

// A narrow tent (half width 0.03) at 0.5 and a wide bump at 0.8: sharp enough
// that point sampling at a voxel step misses it between samples.
ColorAlpha sharpTf(float x) {
  const float tent = std::max(0.0f, 1.0f - std::fabs(x - 0.5f) / 0.03f);
  const float bump = std::exp(-(x - 0.8f) * (x - 0.8f) / (2 * 0.05f * 0.05f));
  return {{0.9f * tent + 0.2f * bump, 0.4f * tent + 0.8f * bump, 0.1f + 0.6f * bump}, 0.8f * tent + 0.3f * bump};
}

TransferTable table(double step, bool preIntegrated, const std::function<ColorAlpha(float)>& f = sharpTf) {
  TransferTable t(f, step);
  if (preIntegrated) t.preIntegrate();
  return t;
}

PartialImage renderWith(const BrickVolume& v, const TransferTable& tf, Classification c, float step, OrbitView view,
                        int size, Shading shading = Shading::None) {
  RenderSettings s;
  s.step = step;
  s.classification = c;
  s.shading = shading;
  s.earlyTermination = 1.0f;
  RenderStats st;
  return render({&v}, makeCamera(view, v.info(), size, size), tf, s, st);
}

}  // namespace

// Opacity: a linear segment from x_f to x_b has optical depth
// L * mean(tau) over [x_f, x_b]; compare with a fine numerical integral.
TEST(PreIntegratedTable, OpacityIsTheIntegralOfTheExtinctionAlongTheSegment) {
  const TransferTable t = table(1.0, true);
  const PreIntegratedTable& pre = *t.preIntegrated();
  for (const auto& [xf, xb] : {std::pair{0.40f, 0.60f}, {0.49f, 0.51f}, {0.9f, 0.2f}, {0.0f, 1.0f}, {0.3f, 0.3f}}) {
    double depth = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
      const float x = xf + (xb - xf) * (float(i) + 0.5f) / float(n);
      depth += -std::log1p(-double(sharpTf(x).alpha)) / n;
    }
    EXPECT_NEAR(pre.segment(xf, xb, 1.0).depth, depth, 2e-3 * depth + 1e-6) << xf << " -> " << xb;
    EXPECT_NEAR(pre.segment(xf, xb, 2.5).depth, 2.5 * pre.segment(xf, xb, 1.0).depth, 1e-12);
  }
  // A span of zero opacity integrates to exactly zero (skipping stays exact).
  EXPECT_EQ(pre.segment(0.1f, 0.3f, 1.0).depth, 0.0);
  EXPECT_EQ(pre.segment(0.3f, 0.1f, 2.0).depth, 0.0);
  // Empty values (outside [0, 1]) add nothing: entering the range from below
  // integrates only the part inside it.
  EXPECT_EQ(pre.segment(-0.5f, -0.1f, 1.0).depth, 0.0);
  EXPECT_NEAR(pre.segment(-0.5f, 0.6f, 1.1).depth, pre.segment(0.0f, 0.6f, 0.6).depth, 1e-9);
  // As the segment shrinks it tends to the point value, continuously.
  const auto p = pre.point(0.51f, 1.0), q = pre.segment(0.51f, 0.51f + 1e-6f, 1.0);
  EXPECT_NEAR(q.depth, p.depth, 1e-3 * p.depth);
  EXPECT_NEAR(q.color.r, p.color.r, 1e-4);
}

// A segment far shorter than an entry that straddles two entries' border
// integrates both: its depth is the length-weighted mean of their slopes,
// continuous as the segment moves across the border (no point rule that
// takes one entry's value whole).
TEST(PreIntegratedTable, AShortSegmentAcrossTwoEntriesWeighsBoth) {
  // Per-voxel opacity 0.2 up to entry 1000's end, 0.6 from entry 1001's start on.
  const double border = 1001.0 / double(PreIntegratedTable::kEntries - 1);
  const auto steps = [&](float x) { return ColorAlpha{{1, 1, 1}, double(x) <= border - 1e-6 ? 0.2f : 0.6f}; };
  const TransferTable t = table(1.0, true, steps);
  const PreIntegratedTable& pre = *t.preIntegrated();
  const double below = pre.point(float(border - 0.5 / 4095), 1.0).depth;  // entry 1000's slope
  const double above = pre.point(float(border + 0.5 / 4095), 1.0).depth;  // entry 1001's slope
  ASSERT_GT(above, 1.5 * below);
  for (const double share : {0.25, 0.5, 0.75}) {
    // 1e-7 long (below 2^-22), `share` of it above the border.
    const double len = 1e-7;
    const float xf = float(border - (1 - share) * len), xb = float(border + share * len);
    const double shareAbove = (border - double(xf)) < 0 ? 1.0 : (double(xb) - border) / (double(xb) - double(xf));
    const double expected = (1 - shareAbove) * below + shareAbove * above;
    EXPECT_NEAR(pre.segment(xf, xb, 1.0).depth, expected, 1e-6 * expected) << "share " << share;
    EXPECT_NEAR(pre.segment(xb, xf, 1.0).depth, expected, 1e-6 * expected) << "share " << share << ", back to front";
  }
}

// The mean colour weighs each value by the extinction there.
TEST(PreIntegratedTable, MeanColourIsExtinctionWeighted) {
  // Red at opacity 0.9 below 0.5, blue at 0.5 above: the red half counts more.
  const auto halves = [](float x) { return x < 0.5f ? ColorAlpha{{1, 0, 0}, 0.9f} : ColorAlpha{{0, 0, 1}, 0.5f}; };
  const TransferTable t = table(1.0, true, halves);
  const Color c = t.preIntegrated()->segment(0.1f, 0.9f, 1.0).color;
  const double red = -std::log1p(-0.9), blue = -std::log1p(-0.5);
  EXPECT_NEAR(c.r, red / (red + blue), 2e-3);
  EXPECT_NEAR(c.b, blue / (red + blue), 2e-3);
  EXPECT_NEAR(t.preIntegrated()->point(0.2f, 1.0).color.r, 1.0f, 1e-6);
}

// Halving the step, both classifications converge to one picture; at equal
// step pre-integration is much closer to it on a sharp transfer function:
// on smooth data (Taylor-Green) by 5-12x from step 1 on, on Marschner-Lobb's
// rings, which the steps here under-sample themselves, by about 2x.
TEST(PreIntegration, ConvergesAndBeatsPointSamplingOnASharpTransferFunction) {
  for (const char* name : {"taylor-green", "marschner-lobb"}) {
  const auto vol = (name[0] == 't' ? makeTaylorGreen(48, 1) : makeMarschnerLobb(48))->loadAll(0);
  const OrbitView view{30, 55, 1};
  const PartialImage reference = renderWith(*vol, table(1.0 / 16, false), Classification::Point, 1.0f / 16, view, 48);
  double previous = 1e9;
  for (const float step : {4.0f, 2.0f, 1.0f, 0.5f, 0.25f, 0.125f}) {
    const double point = farmtest::rmse(renderWith(*vol, table(step, false), Classification::Point, step, view, 48), reference);
    const PartialImage preImg = renderWith(*vol, table(step, true), Classification::PreIntegrated, step, view, 48);
    ASSERT_TRUE(farmtest::premultipliedValid(preImg));
    const double pre = farmtest::rmse(preImg, reference);
    std::printf("%s step %.2f: rmse point %.5f, pre-integrated %.5f\n", name, step, point, pre);
    EXPECT_LT(pre, previous);
    previous = pre;
    if (step >= 1.0f) {
      EXPECT_LT(pre, (name[0] == 't' ? 0.4 : 0.7) * point) << "step " << step;
    }
  }
  EXPECT_LT(previous, 0.003);
  }
}

// Constant data: every segment is degenerate and pre-integration is point
// classification: the homogeneous slab's analytic transmittance.
TEST(PreIntegration, HomogeneousSlabMatchesTheAnalyticTransmittance) {
  const int n = 17;
  const auto vol = farmtest::volumeOf(n, [](int, int, int) { return 0.5f; });
  for (const float alpha : {0.05f, 0.3f, 0.9f}) {
    const auto f = [alpha](float) { return ColorAlpha{{1, 1, 1}, alpha}; };
    for (const float step : {0.5f, 1.5f, 4.0f}) {
      const PartialImage img = renderWith(*vol, table(step, true, f), Classification::PreIntegrated, step, {0, 0, 1}, 9);
      EXPECT_NEAR(img.get(4, 4).a, 1.0 - std::pow(1.0 - alpha, double(n)), 2e-4) << "alpha " << alpha << " step " << step;
    }
  }
}

// Shading composes with pre-integration: the image stays premultiplied and close to the point render.
TEST(PreIntegration, ShadedRendersStayValid) {
  const auto vol = makeMarschnerLobb(40)->loadAll(0);
  const PartialImage pre = renderWith(*vol, table(0.5, true), Classification::PreIntegrated, 0.5f, {30, 60, 1}, 40, Shading::Phong);
  const PartialImage point = renderWith(*vol, table(0.5, false), Classification::Point, 0.5f, {30, 60, 1}, 40, Shading::Phong);
  EXPECT_TRUE(farmtest::premultipliedValid(pre));
  EXPECT_LT(farmtest::rmse(pre, point), 0.05);
  EXPECT_GT(farmtest::meanAlpha(pre), 0.01);
}

// The N opacity maps of a sample job in one pass equal N single renders of
// each curve (max difference 0), for each classification, sampler and a
// time blend, depth layers included.
TEST(OnePassMaps, EqualOneRenderPerCurve) {
  const auto src = makeTaylorGreen(40, 2);
  const auto a = src->loadAll(0), b = src->loadAll(1);
  for (const Classification c : {Classification::Point, Classification::PreIntegrated})
    for (const Interpolation interp : {Interpolation::Trilinear, Interpolation::Nearest})
      for (const bool blend : {false, true}) {
        SCOPED_TRACE(testing::Message() << toString(c) << " " << toString(interp) << (blend ? " blended" : ""));
        const FrameVolume fv{a.get(), blend ? b.get() : nullptr, 0.3f};
        std::vector<TransferTable> curves;
        for (int i = 0; i < 6; ++i) {
          const GaussianTransfer g = GaussianTransfer::singleCurve(6, 0.04f, i);
          curves.push_back(table(0.5, c == Classification::PreIntegrated, [&](float x) { return g(x); }));
        }
        RenderSettings s;
        s.classification = c;
        s.interpolation = interp;
        const Camera cam = makeCamera({40, 70, 1}, a->info(), 40, 36);
        const Bounds3i all{{0, 0, 0}, a->brickGrid()};
        RenderStats st;
        MapLayers layers;
        for (int i = 0; i < 6; ++i) layers.nodes.push_back(GaussianTransfer::center(i, 6));
        layers.nodeScale = 7;
        layers.runOpacity = 0.002;
        const std::vector<PartialImage> maps = renderMaps(fv, cam, curves, s, all, st, &layers);
        ASSERT_EQ(maps.size(), 6u);
        for (int i = 0; i < 6; ++i) {
          RenderStats one;
          MapLayers oneLayers = layers;
          oneLayers.nodes = {layers.nodes[size_t(i)]};
          const PartialImage single = renderMaps(fv, cam, {curves[size_t(i)]}, s, all, one, &oneLayers).front();
          const PartialImage colour = renderPartial(fv, cam, curves[size_t(i)], s, all, one);
          EXPECT_EQ(maxAbsDifference(maps[size_t(i)], single), 0.0f) << "curve " << i;
          float alphaDiff = 0;  // the colour render's alpha is the map (its colour is white, rounded in float)
          for (int y = 0; y < 36; ++y)
            for (int x = 0; x < 40; ++x) alphaDiff = std::max(alphaDiff, std::fabs(maps[size_t(i)].get(x, y).a - colour.get(x, y).a));
          EXPECT_EQ(alphaDiff, 0.0f) << "curve " << i << " against the colour render";
          const std::vector<MapLayer>&l = layers.pixels[size_t(i)], &o = oneLayers.pixels[0];
          ASSERT_EQ(l.size(), o.size());
          size_t differ = 0;
          for (size_t p = 0; p < l.size(); ++p)
            differ += l[p].tau != o[p].tau || l[p].runTau != o[p].runTau || l[p].runDepth != o[p].runDepth ||
                      l[p].restDepth != o[p].restDepth || l[p].up != o[p].up || l[p].down != o[p].down;
          EXPECT_EQ(differ, 0u) << "curve " << i << ": its layers alone and among six";
        }
        EXPECT_GT(farmtest::meanAlpha(maps[2]), 0.005);
      }
}
