#include "farm/samples/depth_layers.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "farm/image/image_io.h"
#include "farm/samples/sample_layout.h"

namespace farm {

DepthRange depthRangeOf(const Camera& camera, const Bounds3f& world) {
  const float radius = length(world.extent()) * 0.5f;
  const float d = length(camera.eye() - world.center());
  return {std::max(0.0f, d - radius), d + radius};
}

uint16_t encodeDepth(float t, const DepthRange& r) {
  if (!(t >= 0)) return 0;  // also NaN
  const float span = r.far - r.near;
  const float d = span > 0 ? clamp01((t - r.near) / span) : 0.0f;
  return uint16_t(1 + std::lround(double(d) * 65534.0));
}

float decodeDepth(uint16_t code) { return code == 0 ? -1.0f : float(code - 1) / 65534.0f; }

DepthStrips::DepthStrips(int curves, int views, int viewWidth, int viewHeight)
    : views_(views), w_(viewWidth), h_(viewHeight) {
  if (curves < 1 || views < 1 || viewWidth < 1 || viewHeight < 1)
    throw std::invalid_argument("DepthStrips: curves, views and view size must be positive");
  strips_.assign(size_t(curves), std::vector<uint16_t>(size_t(views) * viewWidth * viewHeight, 0));
}

void DepthStrips::put(int view, int curve, const std::vector<float>& t, const DepthRange& range) {
  if (view < 0 || view >= views_ || curve < 0 || curve >= curves())
    throw std::out_of_range("DepthStrips::put: view or curve out of range");
  if (t.size() != size_t(w_) * size_t(h_)) throw std::invalid_argument("DepthStrips::put: wrong depth image size");
  std::vector<uint16_t>& s = strips_[size_t(curve)];
  for (int y = 0; y < h_; ++y)
    for (int x = 0; x < w_; ++x) s[size_t(y) * width() + size_t(view * w_ + x)] = encodeDepth(t[size_t(y) * w_ + x], range);
}

uint64_t writeDepthStrips(const std::string& dir, int timestep, int ring, const DepthStrips& strips) {
  uint64_t bytes = 0;
  for (int c = 0; c < strips.curves(); ++c) {
    const std::string path = (std::filesystem::path(dir) / depthStripName(timestep, ring, c)).string();
    writePngGray16(path, strips.width(), strips.height(), strips.strip(c));
    bytes += std::filesystem::file_size(path);
  }
  return bytes;
}

}  // namespace farm
