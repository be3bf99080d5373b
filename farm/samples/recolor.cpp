#include "farm/samples/recolor.h"

namespace farm {

Color recolorPixel(const float* intensity, const std::vector<Color>& colors, const std::vector<float>& alphas) {
  float total = 0;
  for (float a : alphas) total += a > 0 ? a : 0;
  if (!(total > 0)) return {0, 0, 0};
  Color out;
  for (size_t i = 0; i < alphas.size() && i < colors.size(); ++i) {
    const float w = clamp01(intensity[i]) * (alphas[i] > 0 ? alphas[i] : 0) / total;
    out = out + colors[i] * w;
  }
  return {clamp01(out.r), clamp01(out.g), clamp01(out.b)};
}

}  // namespace farm
