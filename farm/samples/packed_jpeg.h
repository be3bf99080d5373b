// JPEG for packed opacity strips. Their three channels are independent
// greyscale maps, not a colour: chroma subsampling (4:2:0, which
// farm/image/image_io.h's writeJpeg uses below quality 90) would average a
// channel's differences from the others over 2x2 pixels and smear one curve
// into the next. So strips are always written 4:4:4, at any quality.
#pragma once

#include <string>
#include <vector>

#include "farm/image/image.h"

namespace farm {

std::vector<unsigned char> encodeStripJpeg(const ImageRGB8& strip, int quality);
// Writes atomically; returns the file's size in bytes.
size_t writeStripJpeg(const std::string& path, const ImageRGB8& strip, int quality);

}  // namespace farm
