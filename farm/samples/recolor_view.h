// Recolouring one view of a ring from its decoded strips with the recolour
// formulas (recolor.h): what a viewer does per pixel, offline. Reads both
// manifest versions (manifest.h): version 1's maps are opacity at peak 1
// (tau = -ln(1 - I), an opaque byte taken as tau = -ln(1/510)) with one
// 16-bit depth per curve (one layer at the depth where it reaches one half,
// curves that never do behind all others); version 2's are optical depth with
// the five kinds of depth layer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"
#include "farm/image/image.h"
#include "farm/samples/manifest.h"
#include "farm/samples/recolor.h"

namespace farm {

// A ring's depth layer of one curve in version 1: 16-bit codes (depth_layers.h).
struct DepthStripImage {
  int width = 0, height = 0;
  std::vector<uint16_t> codes;
};

// The decoded strips of one ring at one time step.
struct RingStrips {
  std::vector<ImageRGB8> maps;                 // one per channel group
  std::vector<std::vector<ImageRGB8>> layers;  // version 2: per layer kind, one per channel group
  std::vector<DepthStripImage> depth16;        // version 1: one per curve
};

// Reads the strips of ring `ring` at time slot `slot` from the set's folder,
// with the depth layers when the set has them (version 2's colour moments
// serve either blend); checks their sizes against the manifest.
RingStrips readRingStrips(const SampleManifest& m, const std::string& folder, const ManifestRing& ring, int slot);

// Curve c's sample at strip pixel (x, y) for every curve (`out` holds m.curves).
void curveSamplesAt(const SampleManifest& m, const RingStrips& strips, int x, int y, bool depthOrder, CurveSample* out);

// The view at `viewRect` of the strips, recoloured (depth order needs the layers).
ImageRGB8 recolorView(const SampleManifest& m, const RingStrips& strips, const Rect2i& viewRect,
                      const std::vector<Color>& colors, const std::vector<float>& alphas, RecolorBlend blend);

}  // namespace farm
