// Lights and Blinn-Phong: the headlight is milestone 1's Phong; a scene light
// is two-sided, lights from its side only, and never breaks colour <= 1.
#include <gtest/gtest.h>

#include <cmath>

#include "farm/shading/blinn_phong.h"

using namespace farm;

TEST(BlinnPhong, HeadlightIsMilestoneOnePhong) {
  const BlinnPhong m;  // ka 0.25, kd 0.65, ks 0.35, shininess 24 (docs/rendering.md)
  const Headlight h;
  const Vec3f ray = normalize(Vec3f{0.3f, -0.2f, 1});
  const Color c{0.4f, 0.6f, 0.2f};
  for (const Vec3f n : {Vec3f{0, 0, -3}, Vec3f{0.5f, 0.1f, -1}, Vec3f{1, 0, 0.2f}, Vec3f{-0.2f, 0.9f, 0.4f}}) {
    // The closed form of milestone 1: ndl = |n.d|/|n|, c (ka + kd ndl) + ks ndl^24, clamped.
    const double ndl = std::fabs(dot(n, ray)) / length(n);
    const double spec = 0.35 * std::pow(ndl, 24.0);
    const Color s = m.shade(c, n, ray, h);
    EXPECT_NEAR(s.r, std::min(1.0, c.r * (0.25 + 0.65 * ndl) + spec), 2e-6);
    EXPECT_NEAR(s.g, std::min(1.0, c.g * (0.25 + 0.65 * ndl) + spec), 2e-6);
    EXPECT_NEAR(s.b, std::min(1.0, c.b * (0.25 + 0.65 * ndl) + spec), 2e-6);
    // Two-sided: a gradient's sign does not matter.
    const Color f = m.shade(c, -n, ray, h);
    EXPECT_EQ(s.r, f.r);
    EXPECT_EQ(s.g, f.g);
  }
}

TEST(BlinnPhong, AZeroNormalLeavesTheColour) {
  const Color c{0.4f, 0.6f, 0.2f};
  const Color s = BlinnPhong{}.shade(c, {0, 0, 0}, {0, 0, 1}, Headlight{});
  EXPECT_EQ(s.r, c.r);
  EXPECT_EQ(s.b, c.b);
}

TEST(BlinnPhong, SceneLightShinesOnItsSideOnly) {
  LightSpec spec;
  spec.kind = LightKind::Scene;
  spec.direction = {0, 0, -1};  // travels down: comes from +z
  const DirectionalLight l = directionalLightOf(spec);
  EXPECT_FLOAT_EQ(l.towards.z, 1);
  const BlinnPhong m = BlinnPhong::of(spec);
  const Color c{0.5f, 0.5f, 0.5f};
  const Vec3f ray = normalize(Vec3f{1, 0, -1});  // looking down at 45 degrees
  // A floor facing up (either winding): lit, diffuse 0.65 * 1, specular where the half vector is.
  const Color lit = m.shade(c, {0, 0, 1}, ray, l);
  EXPECT_EQ(lit.r, m.shade(c, {0, 0, -1}, ray, l).r);
  EXPECT_NEAR(lit.r, 0.5 * (0.25 + 0.65) + 0.35 * std::pow(std::cos(kPi / 8), 24.0), 1e-5);
  // A wall facing the viewer with the light behind it (from +z the wall x = const is grazed: n.l = 0).
  const Color grazed = m.shade(c, {-1, 0, 0}, ray, l);
  EXPECT_NEAR(grazed.r, 0.5 * 0.25, 1e-6);  // ambient only
  // Seen from below, the floor's lit side faces away: only ambient.
  const Color below = m.shade(c, {0, 0, 1}, normalize(Vec3f{1, 0, 1}), l);
  EXPECT_NEAR(below.r, 0.5 * 0.25, 1e-6);
  // Shadow: visibility scales what comes from the light, ambient stays.
  const Color shadowed = m.shade(c, {0, 0, 1}, ray, l, 0.0f);
  EXPECT_NEAR(shadowed.r, 0.5 * 0.25, 1e-6);
}

TEST(BlinnPhong, BrightLightsAreClampedPerChannel) {
  LightSpec spec;
  spec.kind = LightKind::Scene;
  spec.direction = {0, 0, -1};
  spec.intensity = 20;
  spec.color = {1, 0.5f, 0};
  const Color s = BlinnPhong::of(spec).shade({1, 1, 1}, {0, 0, 1}, {0, 0, -1}, directionalLightOf(spec));
  EXPECT_EQ(s.r, 1.0f);
  EXPECT_EQ(s.g, 1.0f);
  EXPECT_NEAR(s.b, 0.25f, 1e-6f);  // no blue in the light: ambient only
}

TEST(Light, DirectionMustNotBeZero) {
  LightSpec spec;
  spec.kind = LightKind::Scene;
  spec.direction = {0, 0, 0};
  EXPECT_THROW(directionalLightOf(spec), std::invalid_argument);
  EXPECT_EQ(headlightOf(LightSpec{}).radiance.g, 1.0f);
}
