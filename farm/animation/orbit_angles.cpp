#include "farm/animation/orbit_angles.h"

#include <cmath>

namespace farm {

namespace {
constexpr float kDegrees = 180.0f / kPi;
// Below this (relative) distance from the axis the azimuth is noise.
constexpr float kAxisEpsilon = 1e-6f;
}  // namespace

float shortestAzimuthDelta(float a, float b) {
  float d = std::fmod(b - a, 360.0f);
  if (d > 180.0f) d -= 360.0f;
  if (d <= -180.0f) d += 360.0f;
  return d;
}

float lerpAzimuth(float a, float b, float t) { return wrapAzimuth(a + shortestAzimuthDelta(a, b) * t); }

float lerpRoll(float a, float b, float t) { return shortestAzimuthDelta(0, a + shortestAzimuthDelta(a, b) * t); }

Vec3f orbitDirection(float azimuthDeg, float zenithDeg) { return orbitFrame({azimuthDeg, zenithDeg}).position; }

OrbitView anglesOf(Vec3f p, const OrbitView& previous) {
  OrbitView v = previous;
  const float r = length(p);
  if (!(r > kAxisEpsilon)) return v;  // the centre: no direction at all
  const float axial = std::sqrt(p.x * p.x + p.y * p.y);
  v.zenith = std::atan2(axial, p.z) * kDegrees;
  if (axial > kAxisEpsilon * r) v.azimuth = wrapAzimuth(std::atan2(p.y, p.x) * kDegrees);
  return v;
}

OrbitView viewWithUp(Vec3f position, Vec3f up, const OrbitView& previous) {
  OrbitView v = anglesOf(position, previous);
  const OrbitFrame upright = orbitFrame({v.azimuth, v.zenith});
  v.roll = shortestAzimuthDelta(0, std::atan2(dot(up, upright.right), dot(up, upright.up)) * kDegrees);
  return v;
}

}  // namespace farm
