// A live preview of a frame (docs/scheduler.md, "Live preview"): the frame
// shrunk to at most `maxWidth` pixels wide, its aspect ratio kept, each
// pixel the mean of the frame's pixels it covers (an area average, so a thin
// line does not flicker in and out as a point sample would).
#pragma once

#include "farm/image/image.h"

namespace farm {

constexpr int kPreviewMaxWidth = 320;

// A frame already no wider than `maxWidth` comes back as it is.
ImageRGB8 previewOf(const ImageRGB8& frame, int maxWidth = kPreviewMaxWidth);

}  // namespace farm
