#include "farm/overlay/text_block.h"

#include <algorithm>
#include <cmath>

namespace farm {

TextBlock::TextBlock(Font& font, const std::string& text, const TextStyle& style, int pixels, int maxWidth)
    : style_(style), pixels_(pixels) {
  const int w = font.measure(text, pixels_);
  if (w > maxWidth && maxWidth > 0)
    pixels_ = std::max(kMinTextPixels, int(std::floor(double(pixels_) * maxWidth / w)));
  bitmap_ = font.render(text, pixels_);
  shadow_ = style.shadow ? std::max(1, int(std::lround(pixels_ / 16.0))) : 0;
}

void TextBlock::draw(OverlayCanvas& canvas, int x, int y) const {
  if (shadow_) canvas.text(bitmap_, x + shadow_, y + shadow_, {0, 0, 0}, 0.7f);
  canvas.text(bitmap_, x, y, style_.color, 1.0f);
}

}  // namespace farm
