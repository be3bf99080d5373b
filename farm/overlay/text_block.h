// One line of overlay text with its drop shadow, measured before it is placed
// (internal to the overlay painter).
#pragma once

#include <string>

#include "farm/job/scene_spec.h"
#include "farm/overlay/font.h"
#include "farm/overlay/overlay_canvas.h"

namespace farm {

class TextBlock {
 public:
  // At most `maxWidth` pixels wide: a longer text is set smaller, down to kMinTextPixels.
  TextBlock(Font& font, const std::string& text, const TextStyle& style, int pixels, int maxWidth);
  int width() const { return bitmap_.width + shadow_; }
  int height() const { return bitmap_.height + shadow_; }
  int pixels() const { return pixels_; }
  void draw(OverlayCanvas& canvas, int x, int y) const;

 private:
  TextBitmap bitmap_;
  TextStyle style_;
  int pixels_ = 0;
  int shadow_ = 0;  // offset of the shadow, 0 without
};

}  // namespace farm
