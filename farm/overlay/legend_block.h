// The colour legend of a frame's transfer function (internal to the overlay
// painter): a bar of the colours over the value range, beside it the opacity
// curve (opacity per voxel, scaled to its maximum) drawn in the same colours
// on a dark band, tick labels of the value range in data units, a title.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "farm/job/scene_spec.h"
#include "farm/overlay/overlay_canvas.h"
#include "farm/overlay/text_block.h"
#include "farm/transfer/transfer_function.h"
#include "farm/volume/brick_volume.h"

namespace farm {

class LegendBlock {
 public:
  LegendBlock(Font& font, const LegendSpec& spec, const VolumeInfo& info, const std::function<ColorAlpha(float)>& tf,
              int frameWidth, int frameHeight, int margin);
  int width() const { return width_; }
  int height() const { return height_; }
  void draw(OverlayCanvas& canvas, int x, int y) const;

 private:
  LegendSpec spec_;
  std::unique_ptr<TextBlock> title_;
  std::vector<TextBlock> labels_;  // min, middle, max
  std::vector<ColorAlpha> ramp_;   // one per pixel along the bar, from the minimum
  float maxAlpha_ = 0;
  int length_ = 0, thickness_ = 0, graph_ = 0, tick_ = 0, gap_ = 0;
  int barX_ = 0, barY_ = 0;  // top left of the colour bar inside the block
  int width_ = 0, height_ = 0;
};

}  // namespace farm
