#include "farm/animation/spline_camera_path.h"

#include <algorithm>
#include <cmath>

#include "farm/animation/orbit_angles.h"
#include "farm/render/frame_setup.h"

namespace farm {

namespace {
// Arc-length table resolution per segment; fine enough that the speed stays
// even where the 3D curve passes close to the centre (wide segments). The
// camera's up is carried along the same samples.
constexpr int kSamples = 256;
// Segments wider than about 168 degrees have their chord pass too close to the
// centre (exactly opposite keyframes: through it), where the direction is
// undefined; they follow the angles instead.
constexpr float kOppositeCosine = -0.98f;
constexpr float kMinZoom = 1e-3f;  // Catmull-Rom may overshoot below zero
// Shorter segments (radians) have no arc to spread a roll by: it follows the time fraction.
constexpr double kMinArc = 1e-9;
// Within kPoleNear degrees of a pole the upright frame's turning is taken out
// and spread over the segment; beyond kPoleFar it is followed as it is; a
// smoothstep between. The upright frame turns by 180 degrees at a crossing,
// and by up to cot(zenith) degrees per degree of sideways travel near one.
constexpr float kPoleNear = 5.0f, kPoleFar = 20.0f;

// 1 near a pole, 0 far from both, for a unit direction.
double nearPole(Vec3f p) {
  const float fromPole = std::acos(std::clamp(std::abs(p.z), 0.0f, 1.0f)) * (180.0f / kPi);
  const double u = std::clamp((kPoleFar - fromPole) / (kPoleFar - kPoleNear), 0.0f, 1.0f);
  return u * u * (3 - 2 * u);
}

template <class T>
T catmullRom(const T& p0, const T& p1, const T& p2, const T& p3, float s) {
  const float s2 = s * s, s3 = s2 * s;
  return (p1 * 2.0f + (p2 - p0) * s + (p0 * 2.0f - p1 * 5.0f + p2 * 4.0f - p3) * s2 +
          (p1 * 3.0f - p0 - p2 * 3.0f + p3) * s3) *
         0.5f;
}

// `v` turned by the smallest rotation that takes unit direction `from` to `to`
// (about from x to), then made exactly perpendicular to `to` again.
Vec3f turnAlong(Vec3f v, Vec3f from, Vec3f to) {
  const Vec3f axis = cross(from, to);
  const float c = dot(from, to);
  if (c > -0.999f) v = v * c + cross(axis, v) + axis * (dot(axis, v) / (1.0f + c));
  return normalize(v - to * dot(v, to));
}

// `up` turned about the viewing direction -position by `angle` radians, the
// roll convention of camera.h (up towards right = forward x up).
Vec3f rollUp(Vec3f up, Vec3f position, double angle) {
  const Vec3f right = cross(-position, up);
  return up * float(std::cos(angle)) + right * float(std::sin(angle));
}

// The roll (radians, (-pi, pi]) that turns `from` onto `to`, both across the
// viewing direction -position.
double rollBetween(Vec3f from, Vec3f to, Vec3f position) {
  return std::atan2(dot(to, cross(-position, from)), dot(to, from));
}

double wrapRadians(double a) {
  a = std::remainder(a, 2 * double(kPi));
  return a <= -double(kPi) ? a + 2 * double(kPi) : a;
}

// The slope (roll per radian of arc) shared at a keyframe between two
// segments that spread rolls a0, a1 over arcs l0, l1: their mean rate,
// limited to keep the spread monotone (Fritsch-Carlson: at most 3 times
// either rate), 0 where they roll opposite ways.
double sharedRate(double a0, double l0, double a1, double l1) {
  const double r0 = a0 / l0, r1 = a1 / l1;
  if (!(r0 * r1 > 0)) return 0;
  const double mean = (a0 + a1) / (l0 + l1);
  const double limit = 3.0 * std::min(std::abs(r0), std::abs(r1));
  return std::clamp(mean, -limit, limit);
}

}  // namespace

SplineCameraPath::SplineCameraPath(const std::vector<Keyframe>& keyframes) {
  for (const Keyframe& k : keyframes) {
    directions_.push_back(orbitDirection(k.azimuth, k.zenith));
    zooms_.push_back(k.zoom);
    views_.push_back(viewOf(k));
  }
  const int segments = std::max(0, int(keyframes.size()) - 1);
  cumulative_.resize(segments);
  uprightTurn_.resize(segments);
  spread_.assign(segments, 0.0);
  for (int s = 0; s < segments; ++s) {
    std::vector<double>& table = cumulative_[s];
    std::vector<double>& turn = uprightTurn_[s];
    table.assign(kSamples + 1, 0.0);
    turn.assign(kSamples + 1, 0.0);
    Vec3f prev = directions_[s];
    OrbitView upright = views_[s];
    upright.roll = 0;
    Vec3f uprightUp = orbitFrame(upright).up;
    for (int j = 1; j <= kSamples; ++j) {
      Vec3f p = curvePoint(s, j);
      if (length(p) == 0) p = prev;  // through the centre: no direction there
      // Arc from the chord; the clamp keeps asin's argument valid.
      const double chord = length(p - prev);
      table[j] = table[j - 1] + 2.0 * std::asin(std::min(1.0, chord * 0.5));
      // How far the upright frame turns against a minimally rotated one over
      // this step; only its part away from the poles is followed.
      upright = anglesOf(p, upright);
      const Vec3f nextUp = orbitFrame(upright).up;
      const double step = rollBetween(turnAlong(uprightUp, prev, p), nextUp, p);
      turn[j] = turn[j - 1] + (1.0 - nearPole(normalize(prev + p))) * step;
      uprightUp = nextUp;
      prev = p;
    }
    spline_.push_back(keyframes[s].easing == KeyframeEasing::Spline && !followsAngles(s) &&
                      segmentLength(s) > kMinArc);
    if (followsAngles(s)) continue;
    // The carried frame at the end, turned as the upright one away from the
    // poles, against the next keyframe's own view: the rest is spread, the
    // shorter way round.
    const Carried end = carry(s, 1.0);
    const double arrival = rollBetween(end.up, orbitFrame(views_[s + 1]).up, end.direction);
    spread_[s] = wrapRadians(arrival - turn[kSamples]);
  }
  // Slopes of each segment's spread: its own rate at a path end (a lone
  // segment spreads evenly), the shared rate between two spline segments.
  startSlope_ = endSlope_ = spread_;
  for (int s = 0; s + 1 < segments; ++s) {
    if (!spline_[s] || !spline_[s + 1]) continue;
    const double rate = sharedRate(spread_[s], segmentLength(s), spread_[s + 1], segmentLength(s + 1));
    endSlope_[s] = rate * segmentLength(s);
    startSlope_[s + 1] = rate * segmentLength(s + 1);
  }
}

SplineCameraPath::Controls SplineCameraPath::controls(int s) const {
  const int last = int(directions_.size()) - 1;
  const int i0 = std::max(0, s - 1), i1 = s, i2 = s + 1, i3 = std::min(last, s + 2);
  return {directions_[i0], directions_[i1], directions_[i2], directions_[i3],
          zooms_[i0],      zooms_[i1],      zooms_[i2],      zooms_[i3]};
}

Vec3f SplineCameraPath::curvePoint(int s, int j) const {
  if (j == 0) return directions_[s];
  const Controls c = controls(s);
  return normalize(catmullRom(c.p0, c.p1, c.p2, c.p3, float(j) / kSamples));
}

SplineCameraPath::Carried SplineCameraPath::carry(int s, double parameter) const {
  const double t = std::clamp(parameter, 0.0, 1.0) * kSamples;
  const int whole = std::min(int(t), kSamples);
  Carried c{directions_[s], orbitFrame(views_[s]).up};
  for (int j = 1; j <= whole; ++j) {
    Vec3f p = curvePoint(s, j);
    if (length(p) == 0) p = c.direction;  // through the centre: no direction there
    c.up = turnAlong(c.up, c.direction, p);
    c.direction = p;
  }
  if (t > whole) {
    const Controls k = controls(s);
    Vec3f p = normalize(catmullRom(k.p0, k.p1, k.p2, k.p3, float(parameter)));
    if (length(p) == 0) p = c.direction;
    c.up = turnAlong(c.up, c.direction, p);
    c.direction = p;
  }
  return c;
}

double SplineCameraPath::curveParameter(int s, double fraction) const {
  const std::vector<double>& table = cumulative_[s];
  const double total = table.back();
  if (!(total > kMinArc)) return fraction;  // the camera does not move: time fraction
  const double target = std::clamp(fraction, 0.0, 1.0) * total;
  const int j = std::clamp(int(std::upper_bound(table.begin(), table.end(), target) - table.begin()) - 1, 0,
                           kSamples - 1);
  const double piece = table[j + 1] - table[j];
  const double within = piece > 0 ? (target - table[j]) / piece : 0.0;
  return (j + within) / kSamples;
}

double SplineCameraPath::rollAt(int s, double parameter, double fraction) const {
  // The upright frame's own turning away from the poles, at the curve parameter.
  const std::vector<double>& turn = uprightTurn_[s];
  const double t = std::clamp(parameter, 0.0, 1.0) * kSamples;
  const int j = std::min(int(t), kSamples - 1);
  const double followed = turn[j] + (turn[j + 1] - turn[j]) * (t - j);
  // The spread: a cubic Hermite from 0 to spread_ with the segment's end slopes.
  const double u = std::clamp(fraction, 0.0, 1.0), u2 = u * u, u3 = u2 * u;
  const double spread = (u3 - 2 * u2 + u) * startSlope_[s] + (3 * u2 - 2 * u3) * spread_[s] + (u3 - u2) * endSlope_[s];
  return followed + spread;
}

float SplineCameraPath::spreadRoll(int s) const { return float(spread_[s] * 180.0 / kPi); }

bool SplineCameraPath::followsAngles(int s) const {
  return dot(directions_[s], directions_[s + 1]) < kOppositeCosine;
}

OrbitView SplineCameraPath::at(int s, double fraction, const OrbitView& previous) const {
  const Controls c = controls(s);
  if (followsAngles(s)) {
    const float u = float(std::clamp(fraction, 0.0, 1.0));
    const OrbitView &a = views_[s], &b = views_[s + 1];
    return {lerpAzimuth(a.azimuth, b.azimuth, u), lerp(a.zenith, b.zenith, u),
            std::max(kMinZoom, catmullRom(c.z0, c.z1, c.z2, c.z3, u)), lerpRoll(a.roll, b.roll, u)};
  }
  const double param = curveParameter(s, fraction);
  const Carried carried = carry(s, param);
  const Vec3f up = rollUp(carried.up, carried.direction, rollAt(s, param, fraction));
  OrbitView v = viewWithUp(carried.direction, up, previous);
  v.zoom = std::max(kMinZoom, catmullRom(c.z0, c.z1, c.z2, c.z3, float(param)));
  return v;
}

}  // namespace farm
