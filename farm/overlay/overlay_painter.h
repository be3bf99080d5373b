// Overlays burned into finished frames (after compositing, before the
// background and encoding): the job's title, a time-step or physical-time
// label and a colour legend of the frame's transfer function. Text is set in
// a font rasterised by FreeType, its height a fraction of the frame height
// (at least kMinTextPixels), so it reads alike at 320x240 and 3840x2160.
//
// Layout: each overlay sits at one of six anchors (upper/lower x left/center/
// right) a margin of 2 % of the shorter side from the edges; overlays at one
// anchor stack inwards in the order title, time label, legend.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/image/image.h"
#include "farm/job/scene_spec.h"
#include "farm/overlay/font.h"
#include "farm/transfer/transfer_function.h"
#include "farm/volume/brick_volume.h"

namespace farm {

// What changes from frame to frame.
struct OverlayFrame {
  double time = 0;  // fractional time step
  int frame = 0;    // frame number (0 for an image)
  std::function<ColorAlpha(float)> transfer;  // the frame's transfer function of normalised value (legend)
};

struct OverlayResult {
  std::vector<Rect2i> boxes;  // one per overlay drawn: nothing outside them was touched
  uint64_t pixels = 0;        // pixels painted (RenderStats::overlayPixels)
};

class OverlayPainter {
 public:
  // `info` gives the legend its value range and default title. Throws FontError without the font.
  OverlayPainter(const OverlaySpec& spec, const VolumeInfo& info, const std::string& fontPath = defaultFontPath());
  ~OverlayPainter();

  // Paints onto `frame` (made whole-frame first when it covers less).
  OverlayResult paint(PartialImage& frame, const OverlayFrame& f);

 private:
  OverlaySpec spec_;
  VolumeInfo info_;
  std::unique_ptr<Font> font_;
};

// The label text of a frame (the time label's format filled in).
std::string timeLabelText(const TimeLabelSpec& spec, double time, int frame);
// Text height in pixels for a frame `frameHeight` pixels high.
int textPixels(const TextStyle& style, int frameHeight);

}  // namespace farm
