// JPEG for packed opacity strips. Their three channels are independent
// greyscale maps, not a colour, and must not leak into each other:
// - Chroma subsampling (4:2:0, which farm/image/image_io.h's writeJpeg uses
//   below quality 90) would average a channel's differences from the others
//   over 2x2 pixels. Strips are never subsampled.
// - The usual RGB -> YCbCr transform quantises the chroma of three unrelated
//   maps coarsely: measured at quality 80, a map alone in R leaks a mean of
//   2.1-2.6 and up to 49 (8-bit steps) into the empty G and B channels. So
//   strips are RGB JPEGs written with libjpeg(-turbo)'s full API: no colour
//   transform (Adobe marker), every channel on the luminance table, each map
//   coded as if it were alone. Measured leak: 0.
// Baseline JPEG that libjpeg, TurboJPEG and browsers decode to RGB.
#pragma once

#include <string>
#include <vector>

#include "farm/image/image.h"

namespace farm {

std::vector<unsigned char> encodeStripJpeg(const ImageRGB8& strip, int quality);
// Writes atomically; returns the file's size in bytes.
size_t writeStripJpeg(const std::string& path, const ImageRGB8& strip, int quality);

// "RGB" (no colour transform) or "YCbCr", for the manifest.
const char* stripJpegColorTransform();

}  // namespace farm
