#include "farm/samples/recolor.h"

#include <algorithm>
#include <cmath>
#include <numeric>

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

Color recolorPixelInDepthOrder(const float* intensity, const float* depth, const std::vector<Color>& colors,
                               const std::vector<float>& alphas) {
  const size_t n = std::min(colors.size(), alphas.size());
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t(0));
  auto key = [&](size_t i) { return depth[i] < 0 ? 2.0f : depth[i]; };  // no crossing: behind all crossings
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return key(a) < key(b); });
  Color out;
  float transmittance = 1;
  for (size_t i : order) {
    const float a = alphas[i] > 0 ? alphas[i] : 0, I = clamp01(intensity[i]);
    const float o = a > 0 ? (I >= 1 ? 1.0f : 1.0f - std::pow(1.0f - I, a)) : 0.0f;
    out = out + colors[i] * (transmittance * o);
    transmittance *= 1 - o;
  }
  return {clamp01(out.r), clamp01(out.g), clamp01(out.b)};
}

}  // namespace farm
