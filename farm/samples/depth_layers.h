// Depth layers (beyond the thesis, its 6.4.7; docs/explorer.md "What a
// sample set stores"): per curve and pixel, what a viewer needs to composite
// the curves in depth order and to colour them between their nodes as the
// farm does (farm/render/raycaster.h, MapLayer):
//   run-share    the share of the curve's optical depth in its first run
//   run-depth    the first run's mean depth, normalised over DepthRange
//   rest-depth   the rest's mean depth
//   colour-up    the mean hat weight of the next colour node (where the
//   colour-down  material lies between nodes), and of the previous one
// each in 8 bits, three curves per RGB JPEG as the maps are packed
// (t0003_ring2_run-depth_curves0-2.jpg). Where a curve has no material its
// depths are no one's concern: they are filled from the nearest pixels that
// have some, so that JPEG sees no edge there.
//
// Depths are normalised by the view's DepthRange: near and far = |eye -
// centre| -/+ the radius of the volume's bounding sphere, so every point of
// the volume lies between them, for every view alike.
//
// Sets of manifest version 1 stored instead one 16-bit PNG per curve: the
// depth where the curve's opacity at peak 1 first reaches one half (0 = never,
// else 1 + round(d * 65534)); decodeDepth16 reads them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/render/camera.h"
#include "farm/render/raycaster.h"
#include "farm/samples/strip_packing.h"

namespace farm {

enum class LayerKind { RunShare, RunDepth, RestDepth, ColourUp, ColourDown };
constexpr int kLayerKinds = 5;
const char* layerKindName(LayerKind kind);  // "run-share", ...
inline LayerKind layerKind(int k) { return LayerKind(k); }

struct DepthRange {
  float near = 0, far = 1;
  // A ray distance as a depth in [0, 1]; -1 stays -1 (no depth).
  float normalised(float t) const;
};
DepthRange depthRangeOf(const Camera& camera, const Bounds3f& world);

// Version 1's 16-bit codes: normalised depth in [0, 1], or -1 for "no crossing".
float decodeDepth16(uint16_t code);

// The layer strips of one ring: one set of packed strips per kind.
class LayerStrips {
 public:
  LayerStrips(int curves, int views, int viewWidth, int viewHeight);
  // View v's layers: layers[c] is curve c's MapLayer for every pixel of the
  // view (row-major), as FrameRenderer::mapLayers gives them.
  void put(int view, const std::vector<std::vector<MapLayer>>& layers, const DepthRange& range);
  const PackedStrips& strips(LayerKind kind) const { return kinds_[size_t(kind)]; }
  int curves() const { return curves_; }

 private:
  int curves_, w_, h_;
  std::vector<PackedStrips> kinds_;
};

// Writes every kind's strips of one ring and time step into `dir` as JPEG
// (layerStripName); returns the bytes written and adds the files to `files`.
uint64_t writeLayerStrips(const std::string& dir, int timestep, int ring, const LayerStrips& strips, int quality,
                          int& files);

// Fills the pixels of `values` that are negative (no value) from the nearest
// pixel of their row that has one, rows without any from the nearest row that
// has; all negative: 0.5. Row-major w x h.
void fillHoles(std::vector<float>& values, int w, int h);

}  // namespace farm
