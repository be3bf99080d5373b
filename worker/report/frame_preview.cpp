#include "worker/report/frame_preview.h"

#include "farm/image/preview_image.h"

namespace worker {

void PreviewThrottle::frameDone(int index, const farm::ImageRGB8& frame, bool last) {
  const Clock::time_point now = Clock::now();
  if (any_ && !last && now - lastTaken_ < interval_) return;
  any_ = true;
  lastTaken_ = now;
  ++taken_;
  sink_(index, farm::previewOf(frame));
}

}  // namespace worker
