#include "farm/accuracy/image_error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace farm {

namespace {

float clamp01f(float v) { return v > 0 ? (v < 1 ? v : 1) : 0; }
// As toRGB8 and quantiseOpacity round.
int level(float v) { return int(std::lround(clamp01f(v) * 255.0f)); }

void checkSameShape(const ChannelImage& a, const ChannelImage& b) {
  if (a.width != b.width || a.height != b.height || a.channels != b.channels || a.values.size() != b.values.size())
    throw std::invalid_argument("image error: images of different shapes (" + std::to_string(a.width) + "x" +
                                std::to_string(a.height) + "x" + std::to_string(a.channels) + " against " +
                                std::to_string(b.width) + "x" + std::to_string(b.height) + "x" +
                                std::to_string(b.channels) + ")");
}

// The 99.9th percentile of per-pixel values (nearest rank).
double percentile999(std::vector<float>& perPixel) {
  if (perPixel.empty()) return 0;
  const size_t k = std::min(perPixel.size() - 1, size_t(std::ceil(0.999 * double(perPixel.size()))) - 1);
  std::nth_element(perPixel.begin(), perPixel.begin() + std::ptrdiff_t(k), perPixel.end());
  return perPixel[k];
}

}  // namespace

ChannelImage colourChannels(const PartialImage& frame, Color bg) {
  ChannelImage out{frame.width(), frame.height(), 3, {}};
  out.values.resize(out.pixels() * 3);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const RGBA p = frame.get(x, y);
      const float t = 1.0f - p.a;
      float* o = &out.values[(size_t(y) * size_t(out.width) + size_t(x)) * 3];
      o[0] = clamp01f(p.r + t * bg.r);
      o[1] = clamp01f(p.g + t * bg.g);
      o[2] = clamp01f(p.b + t * bg.b);
    }
  return out;
}

ChannelImage opacityChannels(const std::vector<PartialImage>& maps) {
  if (maps.empty()) return {};
  ChannelImage out{maps.front().width(), maps.front().height(), int(maps.size()), {}};
  out.values.resize(out.pixels() * maps.size());
  for (size_t c = 0; c < maps.size(); ++c)
    for (int y = 0; y < out.height; ++y)
      for (int x = 0; x < out.width; ++x)
        out.values[(size_t(y) * size_t(out.width) + size_t(x)) * maps.size() + c] = clamp01f(maps[c].get(x, y).a);
  return out;
}

ChannelImage channelsOf(const ImageRGB8& frame) {
  ChannelImage out{frame.width, frame.height, 3, std::vector<float>(frame.rgb.size())};
  for (size_t i = 0; i < frame.rgb.size(); ++i) out.values[i] = float(frame.rgb[i]) / 255.0f;
  return out;
}

namespace {
// The error over every value: `value(a, b)` gives a value's squared
// contribution and its difference in levels (a pixel's worst is its p99.9 sample).
template <class Value>
ImageError errorOver(const ChannelImage& a, const ChannelImage& b, Value value) {
  checkSameShape(a, b);
  ImageError e;
  if (a.values.empty()) return e;
  const size_t ch = size_t(a.channels);
  std::vector<float> worst(a.pixels());
  double sum = 0;
  for (size_t p = 0; p < a.pixels(); ++p) {
    double m = 0;
    for (size_t c = 0; c < ch; ++c) {
      const auto [squared, levels] = value(a.values[p * ch + c], b.values[p * ch + c]);
      sum += squared;
      m = std::max(m, levels);
    }
    worst[p] = float(m);
  }
  e.mse = sum / double(a.values.size());
  e.psnr = psnrOfMse(e.mse);
  e.p999 = percentile999(worst);
  return e;
}
}  // namespace

ImageError imageError(const ChannelImage& a, const ChannelImage& b) {
  return errorOver(a, b, [](float x, float y) {
    const double d = std::abs(level(x) - level(y));
    return std::pair<double, double>{d * d, d};
  });
}

ImageError imageError(const ImageRGB8& a, const ImageRGB8& b) { return imageError(channelsOf(a), channelsOf(b)); }

ImageError expectedError(const ChannelImage& a, const ChannelImage& b) {
  return errorOver(a, b, [](float x, float y) {
    const double d = std::fabs(double(clamp01f(x)) - double(clamp01f(y))) * 255.0;
    const double n = std::floor(d), f = d - n;
    return std::pair<double, double>{n * n + f * (2 * n + 1), std::round(d)};  // the likelier of the two roundings
  });
}

double psnrOfMse(double mse) {
  return mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : std::numeric_limits<double>::infinity();
}

double mseOfPsnr(double psnr) { return std::isfinite(psnr) ? 255.0 * 255.0 * std::pow(10.0, -psnr / 10.0) : 0.0; }

std::string psnrText(double psnr) {
  if (!std::isfinite(psnr)) return "inf";
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", psnr);
  return b;
}

}  // namespace farm
