// The recolour formulas per pixel (farm/samples/recolor.h): the depth order
// of the layers, and the even mix of sets without; opacity that acts.
#include <gtest/gtest.h>

#include <cmath>

#include "farm/samples/map_coding.h"
#include "farm/samples/recolor.h"

namespace farm {
namespace {

const std::vector<Color> kRgb = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

void expectColor(const Color& c, float r, float g, float b, float tolerance = 1e-6f) {
  EXPECT_NEAR(c.r, r, tolerance);
  EXPECT_NEAR(c.g, g, tolerance);
  EXPECT_NEAR(c.b, b, tolerance);
}

// A curve all in its first run at `depth`, optical depth tau at the peak.
CurveSample at(double tau, float depth) {
  CurveSample s;
  s.tau = tau;
  s.runShare = 1;
  s.runDepth = depth;
  return s;
}

TEST(Recolor, DepthOrderPutsTheNearestSubrangeInFront) {
  // Curve 2 is nearest and opaque: it hides the others, whatever their index.
  const CurveSample s[] = {at(50, 0.6f), at(50, 0.4f), at(50, 0.2f)};
  expectColor(recolorPixel(s, Recoloring(kRgb, {0.5f, 0.5f, 0.5f}, 0.5), RecolorBlend::DepthOrder), 0, 0, 1);
  // Mixed evenly all three show (the thesis's figure 6.10).
  expectColor(recolorPixel(s, Recoloring(kRgb, {0.5f, 0.5f, 0.5f}, 0.5), RecolorBlend::Mix), 1.0f / 3, 1.0f / 3,
              1.0f / 3);
  // A half-transparent front layer: over. At the peak opacity x = tau: O = 1 - e^-ln2 = 1/2.
  const CurveSample t[] = {at(0, 0.9f), at(50, 0.4f), at(std::log(2.0), 0.2f)};
  expectColor(recolorPixel(t, Recoloring(kRgb, {0.5f, 0.5f, 0.5f}, 0.5), RecolorBlend::DepthOrder), 0, 0.5f, 0.5f);
}

TEST(Recolor, ACurveIsTwoLayersItsRunAndTheRest) {
  // Curve 0: a quarter of its optical depth in front of curve 1, the rest behind it.
  CurveSample s[2] = {at(4 * std::log(2.0), 0.2f), at(std::log(2.0), 0.5f)};
  s[0].runShare = 0.25;
  s[0].restDepth = 0.8f;
  const std::vector<Color> rg = {{1, 0, 0}, {0, 1, 0}};
  // Layers: red O = 1/2, green O = 1/2, red O = 1 - 1/8.
  const Color c = recolorPixel(s, Recoloring(rg, {0.5f, 0.5f}, 0.5), RecolorBlend::DepthOrder);
  expectColor(c, 0.5f + 0.25f * 0.875f, 0.25f, 0);
  // Equal depths keep curve order, a curve's run before its rest.
  s[1].runDepth = 0.2f;
  const Color d = recolorPixel(s, Recoloring(rg, {0.5f, 0.5f}, 0.5), RecolorBlend::DepthOrder);
  expectColor(d, 0.5f + 0.25f * 0.875f, 0.25f, 0);
}

TEST(Recolor, OpacityActsInEveryMode) {
  // A saturated map (optical depth 40 at the peak) still fades with its opacity,
  // as the farm's render does: O = 1 - exp(-40 k(alpha)).
  const CurveSample s[] = {at(40, 0.5f), at(0, 2), at(0, 2)};
  for (const RecolorBlend blend : {RecolorBlend::DepthOrder, RecolorBlend::Mix}) {
    float last = 2;
    for (float a : {0.5f, 0.05f, 0.005f, 0.0005f}) {
      const Color c = recolorPixel(s, Recoloring(kRgb, {a, 0, 0}, 0.5), blend);
      expectColor(c, float(-std::expm1(-40 * opacityScale(a, 0.5))), 0, 0, 1e-5f);
      EXPECT_LT(c.r, last) << a;
      last = c.r;
    }
  }
  // Scaling every opacity changes the mix too (the thesis's formula did not).
  const CurveSample m[] = {at(0.5, 0.5f), at(0.5, 0.5f), at(0.5, 0.5f)};
  const Color full = recolorPixel(m, Recoloring(kRgb, {0.5f, 0.5f, 0.5f}, 0.5), RecolorBlend::Mix);
  const Color tenth = recolorPixel(m, Recoloring(kRgb, {0.05f, 0.05f, 0.05f}, 0.5), RecolorBlend::Mix);
  EXPECT_LT(tenth.r, 0.5f * full.r);
  // Every opacity 0: black, not NaN.
  for (const RecolorBlend blend : {RecolorBlend::DepthOrder, RecolorBlend::Mix}) {
    const Color black = recolorPixel(s, Recoloring(kRgb, {0, 0, 0}, 0.5), blend);
    expectColor(black, 0, 0, 0);
    EXPECT_FALSE(std::isnan(black.r) || std::isnan(black.g) || std::isnan(black.b));
  }
}

TEST(Recolor, ColourMovesTowardsTheNeighbouringNodes) {
  // Curve 1's material lies a quarter of the way to node 2 on average: its colour too.
  CurveSample s[3] = {at(0, 2), at(50, 0.5f), at(0, 2)};
  s[1].up = 0.25f;
  expectColor(recolorPixel(s, Recoloring(kRgb, {0, 0.5f, 0}, 0.5), RecolorBlend::DepthOrder), 0, 0.75f, 0.25f);
  s[1].up = 0, s[1].down = 0.5f;
  expectColor(recolorPixel(s, Recoloring(kRgb, {0, 0.5f, 0}, 0.5), RecolorBlend::Mix), 0.5f, 0.5f, 0);
  // Beyond the end nodes the farm's colour is the end node's.
  CurveSample e[3] = {at(50, 0.5f), at(0, 2), at(0, 2)};
  e[0].down = 0.5f;
  expectColor(recolorPixel(e, Recoloring(kRgb, {0.5f, 0, 0}, 0.5), RecolorBlend::Mix), 1, 0, 0);
  EXPECT_NEAR(evenCrossingMoment(0.04f, 6), 0.04 * 7 / std::sqrt(2 * M_PI), 1e-7);
}

}  // namespace
}  // namespace farm
