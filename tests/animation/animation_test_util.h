// Small builders for keyframe jobs in the animation tests.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "farm/animation/orbit_angles.h"
#include "farm/job/job_spec.h"

namespace farm::test {

inline Keyframe key(float azimuth, float zenith, float zoom = 1, float time = 0) {
  Keyframe k;
  k.azimuth = azimuth;
  k.zenith = zenith;
  k.zoom = zoom;
  k.time = time;
  return k;
}

inline JobSpec videoJob(std::vector<Keyframe> keys, double duration, double fps) {
  JobSpec job;
  job.kind = JobKind::Video;
  job.video.duration = duration;
  job.video.fps = fps;
  job.keyframes = std::move(keys);
  return job;
}

// Angle between two views' camera directions, degrees.
inline float angleBetween(const OrbitView& a, const OrbitView& b) {
  const Vec3f da = orbitDirection(a.azimuth, a.zenith), db = orbitDirection(b.azimuth, b.zenith);
  return std::acos(std::clamp(dot(da, db), -1.0f, 1.0f)) * 180.0f / kPi;
}

// Angle of the rotation that takes one view's camera frame to the other's,
// degrees: the whole turn of the camera, roll included.
inline float cameraTurn(const OrbitView& a, const OrbitView& b) {
  const OrbitFrame fa = orbitFrame(a), fb = orbitFrame(b);
  const float trace = dot(fa.forward, fb.forward) + dot(fa.right, fb.right) + dot(fa.up, fb.up);
  return std::acos(std::clamp((trace - 1) * 0.5f, -1.0f, 1.0f)) * 180.0f / kPi;
}

inline Keyframe spline(Keyframe k) {
  k.easing = KeyframeEasing::Spline;
  return k;
}

}  // namespace farm::test
