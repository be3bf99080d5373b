#include "farm/transfer/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace farm {

GaussianTransfer::GaussianTransfer(int curves, float sigma, std::vector<Color> colors, std::vector<float> alphas)
    : sigma_(sigma), colors_(std::move(colors)), alphas_(std::move(alphas)) {
  if (curves < 1 || int(colors_.size()) != curves || int(alphas_.size()) != curves)
    throw std::invalid_argument("GaussianTransfer: need one colour and one opacity per curve");
  if (!(sigma > 0)) throw std::invalid_argument("GaussianTransfer: sigma must be positive");
}

GaussianTransfer GaussianTransfer::singleCurve(int curves, float sigma, int i, float peak) {
  std::vector<float> alphas(size_t(curves), 0.0f);
  alphas[size_t(i)] = peak;
  return {curves, sigma, std::vector<Color>(size_t(curves), Color{1, 1, 1}), alphas};
}

GaussianTransfer GaussianTransfer::withDefaultColors(int curves, float sigma, float alpha) {
  std::vector<Color> colors;
  for (int i = 0; i < curves; ++i) colors.push_back(defaultCurveColor(i, curves));
  return {curves, sigma, colors, std::vector<float>(size_t(curves), alpha)};
}

float GaussianTransfer::opacity(float x) const {
  const float inv = 1.0f / (2.0f * sigma_ * sigma_);
  float sum = 0;
  for (int i = 0; i < curves(); ++i) {
    const float d = x - center(i, curves());
    sum += alphas_[size_t(i)] * std::exp(-d * d * inv);
  }
  return clamp01(sum);  // the sum of overlapping curves may pass 1
}

Color GaussianTransfer::color(float x) const {
  const int n = curves();
  if (x <= center(0, n)) return colors_.front();
  if (x >= center(n - 1, n)) return colors_.back();
  const float f = x * float(n + 1) - 1.0f;  // position in node units
  const int i = std::min(int(f), n - 2);
  return lerp(colors_[size_t(i)], colors_[size_t(i) + 1], f - float(i));
}

PiecewiseTransfer::PiecewiseTransfer(std::vector<TransferPoint> points) : points_(std::move(points)) {
  if (points_.empty()) throw std::invalid_argument("PiecewiseTransfer: needs at least one point");
  std::stable_sort(points_.begin(), points_.end(),
                   [](const TransferPoint& a, const TransferPoint& b) { return a.value < b.value; });
}

ColorAlpha PiecewiseTransfer::operator()(float x) const {
  if (x <= points_.front().value) return {points_.front().color, points_.front().alpha};
  if (x >= points_.back().value) return {points_.back().color, points_.back().alpha};
  auto hi = std::upper_bound(points_.begin(), points_.end(), x,
                             [](float v, const TransferPoint& p) { return v < p.value; });
  auto lo = hi - 1;
  const float span = hi->value - lo->value;
  const float t = span > 0 ? (x - lo->value) / span : 1.0f;
  return {lerp(lo->color, hi->color, t), lerp(lo->alpha, hi->alpha, t)};
}

Color defaultCurveColor(int i, int n) {
  // Samples of a viridis-like ramp: dark blue, teal, green, yellow.
  static const Color ramp[] = {{0.267f, 0.005f, 0.329f}, {0.230f, 0.322f, 0.546f}, {0.128f, 0.567f, 0.551f},
                               {0.369f, 0.789f, 0.383f}, {0.993f, 0.906f, 0.144f}};
  const float t = n > 1 ? float(i) / float(n - 1) * 4.0f : 2.0f;
  const int k = std::min(int(t), 3);
  return lerp(ramp[k], ramp[k + 1], t - float(k));
}

}  // namespace farm
