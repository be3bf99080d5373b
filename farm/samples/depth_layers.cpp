#include "farm/samples/depth_layers.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "farm/samples/map_coding.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/samples/sample_layout.h"

namespace farm {

const char* layerKindName(LayerKind kind) {
  switch (kind) {
    case LayerKind::RunShare: return "run-share";
    case LayerKind::RunDepth: return "run-depth";
    case LayerKind::RestDepth: return "rest-depth";
    case LayerKind::ColourUp: return "colour-up";
    case LayerKind::ColourDown: return "colour-down";
  }
  return "?";
}

DepthRange depthRangeOf(const Camera& camera, const Bounds3f& world) {
  const float radius = length(world.extent()) * 0.5f;
  const float d = length(camera.eye() - world.center());
  return {std::max(0.0f, d - radius), d + radius};
}

float DepthRange::normalised(float t) const {
  if (t < 0) return -1;
  const float span = far - near;
  return span > 0 ? clamp01((t - near) / span) : 0.0f;
}

float decodeDepth16(uint16_t code) { return code == 0 ? -1.0f : float(code - 1) / 65534.0f; }

void fillHoles(std::vector<float>& v, int w, int h) {
  std::vector<char> rowHas(size_t(h), 0);
  for (int y = 0; y < h; ++y) {
    float* row = &v[size_t(y) * w];
    int last = -1;  // the last pixel with a value, left of x
    for (int x = 0; x < w; ++x) {
      if (row[x] >= 0) {
        // The hole between last and x: each half from its nearer end.
        for (int k = last + 1; k < x; ++k) row[k] = (last < 0 || k - last > x - k) ? row[x] : row[last];
        last = x;
      }
    }
    if (last < 0) continue;
    for (int k = last + 1; k < w; ++k) row[k] = row[last];
    rowHas[size_t(y)] = 1;
  }
  int lastRow = -1;
  for (int y = 0; y < h; ++y) {
    if (!rowHas[size_t(y)]) continue;
    for (int k = lastRow + 1; k < y; ++k) {
      const int from = (lastRow < 0 || k - lastRow > y - k) ? y : lastRow;
      std::copy_n(&v[size_t(from) * w], size_t(w), &v[size_t(k) * w]);
    }
    lastRow = y;
  }
  if (lastRow < 0) {
    std::fill(v.begin(), v.end(), 0.5f);
    return;
  }
  for (int k = lastRow + 1; k < h; ++k) std::copy_n(&v[size_t(lastRow) * w], size_t(w), &v[size_t(k) * w]);
}

LayerStrips::LayerStrips(int curves, int views, int viewWidth, int viewHeight)
    : curves_(curves), w_(viewWidth), h_(viewHeight) {
  for (int k = 0; k < kLayerKinds; ++k) kinds_.emplace_back(curves, views, viewWidth, viewHeight);
}

void LayerStrips::put(int view, const std::vector<std::vector<MapLayer>>& layers, const DepthRange& range) {
  if (int(layers.size()) != curves_)
    throw std::invalid_argument("LayerStrips::put: " + std::to_string(layers.size()) + " curves' layers for " +
                                std::to_string(curves_));
  const size_t n = size_t(w_) * size_t(h_);
  std::vector<uint8_t> codes(n);
  std::vector<float> depth(n);
  for (int c = 0; c < curves_; ++c) {
    const std::vector<MapLayer>& l = layers[size_t(c)];
    if (l.size() != n) throw std::invalid_argument("LayerStrips::put: wrong layer image size");
    for (size_t p = 0; p < n; ++p) codes[p] = encodeUnit(l[p].tau > 0 ? double(l[p].runTau) / double(l[p].tau) : 0.0);
    kinds_[size_t(LayerKind::RunShare)].putCodes(view, c, codes);
    for (size_t p = 0; p < n; ++p) codes[p] = encodeUnit(l[p].up);
    kinds_[size_t(LayerKind::ColourUp)].putCodes(view, c, codes);
    for (size_t p = 0; p < n; ++p) codes[p] = encodeUnit(l[p].down);
    kinds_[size_t(LayerKind::ColourDown)].putCodes(view, c, codes);
    for (const LayerKind k : {LayerKind::RunDepth, LayerKind::RestDepth}) {
      for (size_t p = 0; p < n; ++p) depth[p] = range.normalised(k == LayerKind::RunDepth ? l[p].runDepth : l[p].restDepth);
      fillHoles(depth, w_, h_);
      for (size_t p = 0; p < n; ++p) codes[p] = encodeUnit(depth[p]);
      kinds_[size_t(k)].putCodes(view, c, codes);
    }
  }
}

uint64_t writeLayerStrips(const std::string& dir, int timestep, int ring, const LayerStrips& strips, int quality,
                          int& files) {
  uint64_t bytes = 0;
  for (int k = 0; k < kLayerKinds; ++k) {
    const std::vector<ImageRGB8>& s = strips.strips(layerKind(k)).strips();
    for (int g = 0; g < int(s.size()); ++g) {
      const std::string name = layerStripName(timestep, ring, layerKindName(layerKind(k)), g, strips.curves());
      bytes += writeStripJpeg((std::filesystem::path(dir) / name).string(), s[size_t(g)], quality);
      ++files;
    }
  }
  return bytes;
}

}  // namespace farm
