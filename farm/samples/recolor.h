// The recolour formula of the object movie (thesis 6.4.4): from the N opacity
// maps I_i of one view and a user's colours C_i and opacities alpha_i,
//   C_out = sum_i I_i * (alpha_i / alpha_T) * C_i,   alpha_T = sum_i alpha_i.
// alpha_T = 0 (every subrange hidden) gives black, never NaN.
#pragma once

#include <vector>

#include "farm/core/vec.h"

namespace farm {

Color recolorPixel(const float* intensities, const std::vector<Color>& colors, const std::vector<float>& alphas);

}  // namespace farm
