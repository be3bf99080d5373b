// The two recolour formulas per pixel (farm/samples/recolor.h): the thesis's
// weighted sum, and the depth order that fixes its figure 6.10.
#include <gtest/gtest.h>

#include <cmath>

#include "farm/samples/recolor.h"

namespace farm {
namespace {

const std::vector<Color> kRgb = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

void expectColor(const Color& c, float r, float g, float b) {
  EXPECT_NEAR(c.r, r, 1e-6f);
  EXPECT_NEAR(c.g, g, 1e-6f);
  EXPECT_NEAR(c.b, b, 1e-6f);
}

TEST(Recolor, WeightedIsTheThesisFormula) {
  const float I[] = {1, 0.5f, 0.25f};
  // alpha_T = 2: weights 0.5, 0.25, 0.25
  expectColor(recolorPixel(I, kRgb, {1, 0.5f, 0.5f}), 0.5f, 0.125f, 0.0625f);
  // One curve alone shows I_i C_i whatever its alpha (alpha_i / alpha_T = 1).
  expectColor(recolorPixel(I, kRgb, {0, 0.3f, 0}), 0, 0.5f, 0);
  // Every alpha 0: black, not NaN.
  const Color black = recolorPixel(I, kRgb, {0, 0, 0});
  expectColor(black, 0, 0, 0);
  EXPECT_FALSE(std::isnan(black.r));
}

TEST(Recolor, DepthOrderPutsTheNearestSubrangeInFront) {
  // Curve 2 is nearest and opaque: it hides the others, whatever their index.
  const float I[] = {1, 1, 1};
  const float D[] = {0.6f, 0.4f, 0.2f};
  expectColor(recolorPixelInDepthOrder(I, D, kRgb, {1, 1, 1}), 0, 0, 1);
  // The weighted formula mixes all three (the thesis's figure 6.10).
  expectColor(recolorPixel(I, kRgb, {1, 1, 1}), 1.0f / 3, 1.0f / 3, 1.0f / 3);
  // Half-transparent front layer: over.
  const float I2[] = {0, 1, 0.5f};
  const Color c = recolorPixelInDepthOrder(I2, D, kRgb, {1, 1, 1});
  expectColor(c, 0, 0.5f, 0.5f);
}

TEST(Recolor, DepthOrderScalesOpticalDepthByAlpha) {
  const float I[] = {0.75f, 0, 0};
  const float D[] = {0.5f, -1, -1};
  // O = 1 - (1 - 0.75)^0.5 = 0.5
  expectColor(recolorPixelInDepthOrder(I, D, kRgb, {0.5f, 0, 0}), 0.5f, 0, 0);
  expectColor(recolorPixelInDepthOrder(I, D, kRgb, {1, 0, 0}), 0.75f, 0, 0);
  // An opaque map stays opaque at any alpha above 0, and vanishes at 0.
  const float opaque[] = {1, 0, 0};
  expectColor(recolorPixelInDepthOrder(opaque, D, kRgb, {0.01f, 0, 0}), 1, 0, 0);
  expectColor(recolorPixelInDepthOrder(opaque, D, kRgb, {0, 1, 1}), 0, 0, 0);
  const Color black = recolorPixelInDepthOrder(opaque, D, kRgb, {0, 0, 0});
  EXPECT_FALSE(std::isnan(black.r) || std::isnan(black.g) || std::isnan(black.b));
}

TEST(Recolor, DepthOrderPutsCurvesWithoutACrossingBehindInCurveOrder) {
  // Curve 0 never reaches half its opacity: it goes behind curve 2's crossing.
  const float I[] = {0.4f, 0, 1};
  const float D[] = {-1, -1, 0.9f};
  expectColor(recolorPixelInDepthOrder(I, D, kRgb, {1, 1, 1}), 0, 0, 1);
  // Two without a crossing: in curve order (0 over 1).
  const float J[] = {0.5f, 0.5f, 0};
  const float E[] = {-1, -1, -1};
  expectColor(recolorPixelInDepthOrder(J, E, kRgb, {1, 1, 1}), 0.5f, 0.25f, 0);
  // Equal depths: curve order too.
  const float F[] = {0.3f, 0.3f, 0.3f};
  expectColor(recolorPixelInDepthOrder(J, F, kRgb, {1, 1, 1}), 0.5f, 0.25f, 0);
}

}  // namespace
}  // namespace farm
