// The global sample grid of one ray (docs/rendering.md, "Samples").
//
// The ray's span [t0, t1] through the whole index domain is cut into segments
// of dt from t0. The ray is marched over intervals [a, b] of that span (the
// whole span, or what clip planes keep); a segment cut by an interval's end is
// a shorter piece. Every piece is represented by its midpoint (point
// classification) or by its two ends (pre-integration), and weighs by its
// length: so the picture is continuous in the camera, no sample sits on a face
// where rounding would keep or drop it, and a piece that grows from nothing
// adds nothing. The grid depends only on the ray and the whole volume, the
// same on every rank; a piece belongs to the renderer that owns the brick of
// its midpoint.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace farm {

// One piece of the grid inside an interval: [start, start + length].
struct RayPiece {
  float start = 0, length = 0;
  double fraction = 1;  // length / dt
  float mid() const { return start + 0.5f * length; }
  float end() const { return start + length; }
};

struct RayGrid {
  float t0 = 0, dt = 1;

  RayGrid() = default;
  RayGrid(float tg0, float step) : t0(tg0), dt(step) {}

  // Segment k is [t0 + k dt, t0 + (k + 1) dt].
  float segmentStart(int64_t k) const { return t0 + float(k) * dt; }
  // The segments that meet [a, b] (a <= b): first and last index.
  int64_t firstSegment(float a) const { return std::max<int64_t>(0, int64_t(std::floor((double(a) - t0) / dt))); }
  int64_t lastSegment(float a, float b) const {
    const int64_t k = int64_t(std::ceil((double(b) - t0) / dt)) - 1;
    return std::max(k, firstSegment(a));
  }
  // Segment k cut to [a, b]; its length may be 0 (then it adds nothing).
  RayPiece piece(int64_t k, float a, float b) const {
    const double s0 = std::max(double(a), double(t0) + double(k) * dt);
    const double s1 = std::min(double(b), double(t0) + double(k + 1) * dt);
    const double len = std::max(0.0, s1 - s0);
    return {float(s0), float(len), len / dt};
  }
  // Segments whose midpoints may lie in [ta, tb], with one of margin each
  // side for rounding (ownership is decided per piece, not by these bounds).
  int64_t firstFrom(float ta) const { return std::max<int64_t>(0, int64_t(std::ceil((ta - t0) / dt - 0.5f)) - 1); }
  int64_t lastUpTo(float tb) const { return int64_t(std::floor((tb - t0) / dt - 0.5f)) + 1; }
};

}  // namespace farm
