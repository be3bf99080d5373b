#include "farm/samples/recolor.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "farm/samples/map_coding.h"

namespace farm {

float evenCrossingMoment(float sigma, int curves) {
  return float(double(sigma) * double(curves + 1) / std::sqrt(2 * M_PI));
}

Recoloring::Recoloring(std::vector<Color> c, const std::vector<float>& alphas, double peak) : colors(std::move(c)) {
  if (colors.size() != alphas.size() || colors.empty())
    throw std::invalid_argument("Recoloring: need one colour and one opacity per curve");
  for (float a : alphas) scales.push_back(opacityScale(a, peak));
}

namespace {

Color curveColor(const CurveSample& s, const std::vector<Color>& c, int i) {
  const int n = int(c.size());
  const Color& up = c[size_t(std::min(i + 1, n - 1))];
  const Color& down = c[size_t(std::max(i - 1, 0))];
  return c[size_t(i)] * (1 - s.up - s.down) + up * s.up + down * s.down;
}

Color clamped(Color c) { return {clamp01(c.r), clamp01(c.g), clamp01(c.b)}; }

}  // namespace

Color recolorPixel(const CurveSample* s, const Recoloring& r, RecolorBlend blend) {
  const int n = int(r.colors.size());
  if (blend == RecolorBlend::Mix) {
    double X = 0;
    Color sum;
    for (int i = 0; i < n; ++i) {
      const double x = s[i].tau * r.scales[size_t(i)];
      if (!(x > 0)) continue;
      X += x;
      sum = sum + curveColor(s[i], r.colors, i) * float(x);
    }
    return X > 0 ? clamped(sum * float(-std::expm1(-X) / X)) : Color{};
  }
  struct Layer {
    float depth;
    double x;
    Color color;
  };
  Layer layers[2 * 64];
  int count = 0;
  for (int i = 0; i < n && i < 64; ++i) {
    const double x = s[i].tau * r.scales[size_t(i)];
    if (!(x > 0)) continue;
    const Color c = curveColor(s[i], r.colors, i);
    const double share = std::clamp(s[i].runShare, 0.0, 1.0);
    layers[count++] = {s[i].runDepth, x * share, c};
    layers[count++] = {s[i].restDepth, x * (1 - share), c};
  }
  std::stable_sort(layers, layers + count, [](const Layer& a, const Layer& b) { return a.depth < b.depth; });
  Color out;
  double T = 1;
  for (int j = 0; j < count; ++j) {
    const double o = -std::expm1(-layers[j].x);
    out = out + layers[j].color * float(T * o);
    T *= 1 - o;
  }
  return clamped(out);
}

}  // namespace farm
