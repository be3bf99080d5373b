#include "farm/overlay/legend_block.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "farm/overlay/overlay_painter.h"

namespace farm {

namespace {

// A one-pixel frame just inside `r`.
void outline(OverlayCanvas& c, const Rect2i& r, Color ink) {
  c.fill({r.x0, r.y0, r.x1, r.y0 + 1}, ink, 0.9f);
  c.fill({r.x0, r.y1 - 1, r.x1, r.y1}, ink, 0.9f);
  c.fill({r.x0, r.y0 + 1, r.x0 + 1, r.y1 - 1}, ink, 0.9f);
  c.fill({r.x1 - 1, r.y0 + 1, r.x1, r.y1 - 1}, ink, 0.9f);
}

std::string valueLabel(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

}  // namespace

LegendBlock::LegendBlock(Font& font, const LegendSpec& spec, const VolumeInfo& info,
                         const std::function<ColorAlpha(float)>& tf, int frameWidth, int frameHeight, int margin)
    : spec_(spec) {
  const int px = textPixels(spec.style, frameHeight);
  const int usable = std::max(1, frameWidth - 2 * margin);
  const std::string title = spec.title.empty() ? info.name : spec.title;
  if (!title.empty()) title_ = std::make_unique<TextBlock>(font, title, spec.style, px, usable);
  const double lo = info.valueMin, hi = info.valueMax;
  for (double f : {0.0, 0.5, 1.0}) labels_.emplace_back(font, valueLabel(lo + f * (hi - lo)), spec.style, px, usable);
  int labelW = 0, labelH = 0;
  for (const TextBlock& t : labels_) labelW = std::max(labelW, t.width()), labelH = std::max(labelH, t.height());
  const int titleH = title_ ? title_->height() : 0;
  thickness_ = std::max(6, int(std::lround(0.8 * px)));
  graph_ = spec.opacity ? 2 * thickness_ : 0;
  tick_ = std::max(2, px / 4);
  gap_ = std::max(2, px / 4);
  if (spec.vertical) {
    const int room = frameHeight - 2 * margin - titleH - gap_ - labelH;
    length_ = std::max(16, std::min(int(std::lround(spec.length * frameHeight)), room));
    barX_ = 1 + graph_;  // one pixel of frame around graph and bar
    barY_ = titleH + (titleH ? gap_ : 0) + std::max(1, labelH / 2);
    width_ = std::max(title_ ? title_->width() : 0, barX_ + thickness_ + 1 + tick_ + gap_ + labelW);
    height_ = barY_ + length_ + std::max(1, (labelH + 1) / 2);
  } else {
    length_ = std::max(16, std::min(int(std::lround(spec.length * frameWidth)), usable));
    barX_ = 1;
    barY_ = titleH + (titleH ? gap_ : 0) + graph_ + 1;
    width_ = std::max({title_ ? title_->width() : 0, length_ + 2, 3 * labelW});
    height_ = barY_ + thickness_ + 1 + tick_ + gap_ + labelH;
  }
  for (int i = 0; i < length_; ++i) {
    ramp_.push_back(tf((float(i) + 0.5f) / float(length_)));
    maxAlpha_ = std::max(maxAlpha_, ramp_.back().alpha);
  }
}

void LegendBlock::draw(OverlayCanvas& c, int x, int y) const {
  const Color ink = spec_.style.color;
  if (title_) title_->draw(c, x, y);
  const int bx = x + barX_, by = y + barY_;
  if (spec_.vertical) {
    // Value grows upwards: row r of the bar shows ramp_[length - 1 - r].
    if (graph_) c.fill({bx - graph_, by, bx, by + length_}, {0, 0, 0}, 0.45f);
    for (int r = 0; r < length_; ++r) {
      const ColorAlpha& ca = ramp_[size_t(length_ - 1 - r)];
      c.fill({bx, by + r, bx + thickness_, by + r + 1}, ca.color, 1.0f);
      if (graph_ && maxAlpha_ > 0) {
        const int bar = int(std::lround(graph_ * ca.alpha / maxAlpha_));
        c.fill({bx - bar, by + r, bx, by + r + 1}, ca.color, 1.0f);
      }
    }
    // Frame, ticks and labels: max at the top, the middle, min at the bottom.
    outline(c, {bx - graph_ - 1, by - 1, bx + thickness_ + 1, by + length_ + 1}, ink);
    for (int k = 0; k < 3; ++k) {
      const int ty = by + (k == 2 ? 0 : k == 1 ? length_ / 2 : length_ - 1);
      c.fill({bx + thickness_ + 1, ty, bx + thickness_ + 1 + tick_, ty + 1}, ink, 1.0f);
      const TextBlock& t = labels_[size_t(k)];
      t.draw(c, bx + thickness_ + 1 + tick_ + gap_, std::clamp(ty - t.height() / 2, y, y + height_ - t.height()));
    }
  } else {
    if (graph_) c.fill({bx, by - graph_, bx + length_, by}, {0, 0, 0}, 0.45f);
    for (int i = 0; i < length_; ++i) {
      const ColorAlpha& ca = ramp_[size_t(i)];
      c.fill({bx + i, by, bx + i + 1, by + thickness_}, ca.color, 1.0f);
      if (graph_ && maxAlpha_ > 0) {
        const int bar = int(std::lround(graph_ * ca.alpha / maxAlpha_));
        c.fill({bx + i, by - bar, bx + i + 1, by}, ca.color, 1.0f);
      }
    }
    outline(c, {bx - 1, by - graph_ - 1, bx + length_ + 1, by + thickness_ + 1}, ink);
    const int ly = by + thickness_ + 1 + tick_ + gap_;
    for (int k = 0; k < 3; ++k) {
      const int tx = bx + (k == 0 ? 0 : k == 1 ? length_ / 2 : length_ - 1);
      c.fill({tx, by + thickness_ + 1, tx + 1, by + thickness_ + 1 + tick_}, ink, 1.0f);
      const TextBlock& t = labels_[size_t(k)];
      const int lx = k == 0 ? bx : k == 1 ? tx - t.width() / 2 : bx + length_ - t.width();
      t.draw(c, std::clamp(lx, x, x + width_ - t.width()), ly);
    }
  }
}

}  // namespace farm
