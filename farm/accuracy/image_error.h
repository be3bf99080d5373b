// The one definition of an output's error (docs/accuracy.md, "The error"):
// its 8-bit values against those of the converged render of the same job
// (the same camera, size, data and transfer function at step 1/16,
// pre-integrated, without early termination; converged.h). Everything that
// states an error uses this: the statistics, the estimate, the tests and
// bench_accuracy.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "farm/core/vec.h"
#include "farm/image/image.h"

namespace farm {

// What an output stores, before its 8-bit rounding: per pixel, R, G and B over
// the background for a colour frame, or the N opacities of a sample view's
// opacity maps. Values in [0, 1], pixel-major (the channels of a pixel side by side).
struct ChannelImage {
  int width = 0, height = 0, channels = 0;
  std::vector<float> values;
  size_t pixels() const { return size_t(width) * size_t(height); }
  bool empty() const { return values.empty(); }
};

// A premultiplied frame over its background: what toRGB8 rounds.
ChannelImage colourChannels(const PartialImage& frame, Color background);
// The opacity maps of one view (maps[c] of curve c, of one frame size): what PackedStrips rounds.
ChannelImage opacityChannels(const std::vector<PartialImage>& maps);
// An 8-bit frame (its values / 255).
ChannelImage channelsOf(const ImageRGB8& frame);

struct ImageError {
  double mse = 0;                                         // mean squared difference of the 8-bit values, in levels^2
  double psnr = std::numeric_limits<double>::infinity();  // 10 log10(255^2 / mse), dB
  double p999 = 0;  // 99.9th percentile over pixels of the pixel's largest channel difference, levels
};

// The error of `image` against `converged`, both rounded to 8 bits as the
// outputs are (round half up). Same size and channels, else std::invalid_argument.
ImageError imageError(const ChannelImage& image, const ChannelImage& converged);
ImageError imageError(const ImageRGB8& image, const ImageRGB8& converged);

// The error to expect between the 8-bit roundings of two float images whose
// rounding offsets are unrelated: a value that differs by e levels (n = floor e,
// f = e - n) rounds n apart with probability 1 - f and n + 1 apart with
// probability f, so it adds n^2 + f (2n + 1) to the squared error. How the
// estimate turns a float difference into the 8-bit PSNR the output will have.
ImageError expectedError(const ChannelImage& image, const ChannelImage& converged);

double psnrOfMse(double mse);  // levels^2 -> dB (infinite for 0)
double mseOfPsnr(double psnr);
// "46.2" (one decimal) or "inf".
std::string psnrText(double psnr);

}  // namespace farm
