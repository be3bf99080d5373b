#include "farm/animation/orbit_angles.h"

#include <cmath>

namespace farm {

namespace {
constexpr float kDegrees = 180.0f / kPi;
// Below this (relative) distance from the axis the azimuth is noise.
constexpr float kAxisEpsilon = 1e-6f;
}  // namespace

float wrapAzimuth(float degrees) {
  float a = std::fmod(degrees, 360.0f);
  if (a < 0) a += 360.0f;
  return a >= 360.0f ? 0.0f : a;  // -1e-8 + 360 rounds to 360
}

float shortestAzimuthDelta(float a, float b) {
  float d = std::fmod(b - a, 360.0f);
  if (d > 180.0f) d -= 360.0f;
  if (d <= -180.0f) d += 360.0f;
  return d;
}

float lerpAzimuth(float a, float b, float t) { return wrapAzimuth(a + shortestAzimuthDelta(a, b) * t); }

Vec3f orbitDirection(float azimuthDeg, float zenithDeg) {
  const float th = radians(zenithDeg), ph = radians(azimuthDeg);
  return {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
}

OrbitView anglesOf(Vec3f p, const OrbitView& previous) {
  OrbitView v = previous;
  const float r = length(p);
  if (!(r > kAxisEpsilon)) return v;  // the centre: no direction at all
  const float axial = std::sqrt(p.x * p.x + p.y * p.y);
  v.zenith = std::atan2(axial, p.z) * kDegrees;
  if (axial > kAxisEpsilon * r) v.azimuth = wrapAzimuth(std::atan2(p.y, p.x) * kDegrees);
  return v;
}

}  // namespace farm
