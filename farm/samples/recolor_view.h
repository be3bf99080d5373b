// Recolouring one view of a ring from its decoded packed strips with the
// recolour formula (recolor.h): what a viewer does per pixel, offline.
#pragma once

#include <vector>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"
#include "farm/image/image.h"

namespace farm {

// packedStrips: the ring's channel groups in order (group g holds curves
// 3g..3g+2 in R, G, B); viewRect: the view's pixels in them; one colour and one
// opacity per curve (their count is the number of curves).
ImageRGB8 recolorView(const std::vector<ImageRGB8>& packedStrips, const Rect2i& viewRect,
                      const std::vector<Color>& colors, const std::vector<float>& alphas);

}  // namespace farm
