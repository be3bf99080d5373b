#include "farm/animation/spline_camera_path.h"

#include <algorithm>
#include <cmath>

#include "farm/animation/orbit_angles.h"

namespace farm {

namespace {
// Arc-length table resolution per segment; fine enough that the speed stays
// even where the 3D curve passes close to the centre (wide segments).
constexpr int kSamples = 256;
// Segments wider than about 168 degrees have their chord pass too close to the
// centre (exactly opposite keyframes: through it), where the direction is
// undefined; they follow the angles instead.
constexpr float kOppositeCosine = -0.98f;
constexpr float kMinZoom = 1e-3f;  // Catmull-Rom may overshoot below zero

template <class T>
T catmullRom(const T& p0, const T& p1, const T& p2, const T& p3, float s) {
  const float s2 = s * s, s3 = s2 * s;
  return (p1 * 2.0f + (p2 - p0) * s + (p0 * 2.0f - p1 * 5.0f + p2 * 4.0f - p3) * s2 +
          (p1 * 3.0f - p0 - p2 * 3.0f + p3) * s3) *
         0.5f;
}

}  // namespace

SplineCameraPath::SplineCameraPath(const std::vector<Keyframe>& keyframes) {
  for (const Keyframe& k : keyframes) {
    directions_.push_back(orbitDirection(k.azimuth, k.zenith));
    zooms_.push_back(k.zoom);
    angles_.push_back({k.azimuth, k.zenith, k.zoom});
  }
  const int segments = std::max(0, int(keyframes.size()) - 1);
  cumulative_.resize(segments);
  for (int s = 0; s < segments; ++s) {
    const Controls c = controls(s);
    std::vector<double>& table = cumulative_[s];
    table.assign(kSamples + 1, 0.0);
    Vec3f prev = directions_[s];
    for (int j = 1; j <= kSamples; ++j) {
      Vec3f p = normalize(catmullRom(c.p0, c.p1, c.p2, c.p3, float(j) / kSamples));
      if (length(p) == 0) p = prev;  // through the centre: no direction there
      // Arc from the chord; the clamp keeps asin's argument valid.
      const double chord = length(p - prev);
      table[j] = table[j - 1] + 2.0 * std::asin(std::min(1.0, chord * 0.5));
      prev = p;
    }
  }
}

SplineCameraPath::Controls SplineCameraPath::controls(int s) const {
  const int last = int(directions_.size()) - 1;
  const int i0 = std::max(0, s - 1), i1 = s, i2 = s + 1, i3 = std::min(last, s + 2);
  return {directions_[i0], directions_[i1], directions_[i2], directions_[i3],
          zooms_[i0],      zooms_[i1],      zooms_[i2],      zooms_[i3]};
}

double SplineCameraPath::curveParameter(int s, double fraction) const {
  const std::vector<double>& table = cumulative_[s];
  const double total = table.back();
  if (!(total > 1e-9)) return fraction;  // the camera does not move: time fraction
  const double target = std::clamp(fraction, 0.0, 1.0) * total;
  const int j = std::clamp(int(std::upper_bound(table.begin(), table.end(), target) - table.begin()) - 1, 0,
                           kSamples - 1);
  const double piece = table[j + 1] - table[j];
  const double within = piece > 0 ? (target - table[j]) / piece : 0.0;
  return (j + within) / kSamples;
}

bool SplineCameraPath::followsAngles(int s) const {
  return dot(directions_[s], directions_[s + 1]) < kOppositeCosine;
}

OrbitView SplineCameraPath::at(int s, double fraction, const OrbitView& previous) const {
  const Controls c = controls(s);
  if (followsAngles(s)) {
    const float u = float(std::clamp(fraction, 0.0, 1.0));
    const OrbitView &a = angles_[s], &b = angles_[s + 1];
    return {lerpAzimuth(a.azimuth, b.azimuth, u), lerp(a.zenith, b.zenith, u),
            std::max(kMinZoom, catmullRom(c.z0, c.z1, c.z2, c.z3, u))};
  }
  const float param = float(curveParameter(s, fraction));
  OrbitView v = anglesOf(catmullRom(c.p0, c.p1, c.p2, c.p3, param), previous);
  v.zoom = std::max(kMinZoom, catmullRom(c.z0, c.z1, c.z2, c.z3, param));
  return v;
}

}  // namespace farm
