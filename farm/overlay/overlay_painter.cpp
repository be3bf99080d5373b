#include "farm/overlay/overlay_painter.h"

#include <algorithm>
#include <cmath>

#include "farm/overlay/legend_block.h"
#include "farm/overlay/overlay_canvas.h"
#include "farm/overlay/text_block.h"
#include "farm/scene/time_label.h"

namespace farm {

int textPixels(const TextStyle& style, int frameHeight) {
  return std::max(kMinTextPixels, int(std::lround(double(style.size) * frameHeight)));
}

std::string timeLabelText(const TimeLabelSpec& spec, double time, int frame) {
  TimeLabelValues v;
  v.step = int(std::floor(time + 0.5));  // the step shown without blending: round half up
  v.time = spec.timeStart + spec.timePerStep * time;
  v.frame = frame;
  return formatTimeLabel(spec.format, v);
}

OverlayPainter::OverlayPainter(const OverlaySpec& spec, const VolumeInfo& info, const std::string& fontPath)
    : spec_(spec), info_(info), font_(std::make_unique<Font>(fontPath)) {}

OverlayPainter::~OverlayPainter() = default;

OverlayResult OverlayPainter::paint(PartialImage& frame, const OverlayFrame& f) {
  OverlayResult result;
  if (!spec_.any()) return result;
  const int W = frame.width(), H = frame.height();
  if (!(frame.rect() == Rect2i{0, 0, W, H})) frame = frame.cropped({0, 0, W, H});
  OverlayCanvas canvas(frame);
  const int margin = std::max(4, int(std::lround(0.02 * std::min(W, H))));
  const int usable = std::max(1, W - 2 * margin);

  // Everything is measured first, then placed: per anchor, inwards from the edge.
  struct Item {
    OverlayPosition at;
    int w, h;
    std::function<void(int, int)> draw;
  };
  std::vector<Item> items;
  std::unique_ptr<TextBlock> title, label;
  std::unique_ptr<LegendBlock> legend;
  if (spec_.title) {
    title = std::make_unique<TextBlock>(*font_, spec_.title->text, spec_.title->style, textPixels(spec_.title->style, H), usable);
    items.push_back({spec_.title->position, title->width(), title->height(), [&](int x, int y) { title->draw(canvas, x, y); }});
  }
  if (spec_.timeLabel) {
    label = std::make_unique<TextBlock>(*font_, timeLabelText(*spec_.timeLabel, f.time, f.frame), spec_.timeLabel->style,
                                        textPixels(spec_.timeLabel->style, H), usable);
    items.push_back({spec_.timeLabel->position, label->width(), label->height(), [&](int x, int y) { label->draw(canvas, x, y); }});
  }
  if (spec_.legend && f.transfer) {
    legend = std::make_unique<LegendBlock>(*font_, *spec_.legend, info_, f.transfer, W, H, margin);
    items.push_back({spec_.legend->position, legend->width(), legend->height(), [&](int x, int y) { legend->draw(canvas, x, y); }});
  }
  int stacked[6] = {0, 0, 0, 0, 0, 0};
  const int gap = std::max(2, margin / 2);
  for (const Item& it : items) {
    const int a = int(it.at);
    const bool upper = it.at == OverlayPosition::UpperLeft || it.at == OverlayPosition::UpperCenter ||
                       it.at == OverlayPosition::UpperRight;
    const bool left = it.at == OverlayPosition::UpperLeft || it.at == OverlayPosition::LowerLeft;
    const bool right = it.at == OverlayPosition::UpperRight || it.at == OverlayPosition::LowerRight;
    const int x = left ? margin : right ? W - margin - it.w : (W - it.w) / 2;
    int y = upper ? margin + stacked[a] : H - margin - stacked[a] - it.h;
    // On a narrow frame a centred overlay may meet a corner's: move it inwards past what it meets.
    for (bool moved = true; moved;) {
      moved = false;
      for (const Rect2i& b : result.boxes)
        if (!Rect2i{x, y, x + it.w, y + it.h}.intersect(b).empty()) {
          y = upper ? b.y1 + gap : b.y0 - gap - it.h;
          moved = true;
        }
    }
    stacked[a] = upper ? y + it.h + gap - margin : H - margin - y + gap;
    it.draw(x, y);
    const Rect2i box = Rect2i{x, y, x + it.w, y + it.h}.intersect({0, 0, W, H});
    if (!box.empty()) result.boxes.push_back(box);
  }
  result.pixels = canvas.painted();
  return result;
}

}  // namespace farm
