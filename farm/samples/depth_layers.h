// Depth layers (beyond the thesis, its 6.4.7): per curve and pixel, the depth
// at which that curve's accumulated opacity first reaches one half, so that a
// viewer can order the subranges front to back.
//
// Input is the ray distance t (world units from the eye along the unit ray
// direction) per pixel, negative or NaN where the opacity never reaches 0.5.
// The ray caster does not report it yet (see the report of issue 5); everything
// after it is here. Stored as a 16-bit greyscale PNG per curve and ring strip:
//   0            the opacity never reaches 0.5 (no crossing)
//   1 + round(d * 65534), d = (t - near) / (far - near) clamped to [0, 1],
// where near and far = |eye - centre| -/+ radius of the volume's bounding
// sphere: every point of the volume lies between them, for every view alike.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/render/camera.h"

namespace farm {

struct DepthRange {
  float near = 0, far = 1;
};
DepthRange depthRangeOf(const Camera& camera, const Bounds3f& world);

uint16_t encodeDepth(float t, const DepthRange& range);
// Normalised depth in [0, 1], or -1 for "no crossing".
float decodeDepth(uint16_t code);

// The depth strips of one ring: one 16-bit image per curve, views side by side.
class DepthStrips {
 public:
  DepthStrips(int curves, int views, int viewWidth, int viewHeight);
  // View v's half-opacity ray distances of curve c, row-major viewWidth x viewHeight.
  void put(int view, int curve, const std::vector<float>& halfOpacityDistance, const DepthRange& range);
  const std::vector<uint16_t>& strip(int curve) const { return strips_[size_t(curve)]; }
  int width() const { return views_ * w_; }
  int height() const { return h_; }
  int curves() const { return int(strips_.size()); }

 private:
  int views_, w_, h_;
  std::vector<std::vector<uint16_t>> strips_;
};

// Writes one PNG per curve into `dir` (depthStripName); returns the bytes written.
uint64_t writeDepthStrips(const std::string& dir, int timestep, int ring, const DepthStrips& strips);

}  // namespace farm
