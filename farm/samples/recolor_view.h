// Recolouring one view of a ring from its decoded packed strips with the
// recolour formulas (recolor.h): what a viewer does per pixel, offline.
#pragma once

#include <cstdint>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"
#include "farm/image/image.h"

namespace farm {

// A ring's depth layer of one curve as stored: 16-bit codes (depth_layers.h).
struct DepthStripImage {
  int width = 0, height = 0;
  std::vector<uint16_t> codes;
};

// packedStrips: the ring's channel groups in order (group g holds curves
// 3g..3g+2 in R, G, B); viewRect: the view's pixels in them; one colour and one
// opacity per curve (their count is the number of curves).
ImageRGB8 recolorView(const std::vector<ImageRGB8>& packedStrips, const Rect2i& viewRect,
                      const std::vector<Color>& colors, const std::vector<float>& alphas);
// The same in depth order, with the ring's depth strips (one per curve).
ImageRGB8 recolorViewInDepthOrder(const std::vector<ImageRGB8>& packedStrips,
                                  const std::vector<DepthStripImage>& depthStrips, const Rect2i& viewRect,
                                  const std::vector<Color>& colors, const std::vector<float>& alphas);

}  // namespace farm
