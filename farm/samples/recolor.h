// The recolour formulas of the object movie, per pixel, from the N opacity
// maps I_i of one view and a user's colours C_i and opacities alpha_i.
//
// Weighted (thesis 6.4.4):
//   C_out = sum_i I_i * (alpha_i / alpha_T) * C_i,   alpha_T = sum_i alpha_i.
// alpha_T = 0 (every subrange hidden) gives black, never NaN. Without depth
// it cannot know which subrange is in front (the thesis's figure 6.10).
//
// Depth order, for sets with depth layers (docs/explorer.md): d_i is the
// normalised depth at which curve i's accumulated opacity reaches one half
// (negative where it never does). The curves are sorted by d_i, nearest
// first (curves without a crossing after all others; ties in curve order),
// and composited front to back with "over", curve i a layer of colour C_i and
// opacity O_i = 1 - (1 - I_i)^alpha_i (the map's optical depth scaled by
// alpha_i, as alpha_i scales the curve's opacity in the farm's transfer
// function; O_i = 0 for alpha_i = 0):
//   C_out = sum_k T_k O_(k) C_(k),   T_k = prod_{j<k} (1 - O_(j)).
// All alphas 0 gives black too.
// The explorer page's shader (client/explorer/js/renderer.js) is the same arithmetic.
#pragma once

#include <vector>

#include "farm/core/vec.h"

namespace farm {

enum class RecolorBlend { Weighted, DepthOrder };

Color recolorPixel(const float* intensities, const std::vector<Color>& colors, const std::vector<float>& alphas);
Color recolorPixelInDepthOrder(const float* intensities, const float* depths, const std::vector<Color>& colors,
                               const std::vector<float>& alphas);

}  // namespace farm
