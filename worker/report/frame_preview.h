// The live preview's source on farm-render's world rank 0 (docs/scheduler.md,
// "Live preview"): the job calls it with every frame (or samples view) it has
// finished; at most once a second, and always for the last one, it shrinks
// the frame (farm/image/preview_image.h) and hands it on. The main thread
// pays the shrink only; the PNG is encoded on the reporter's thread.
#pragma once

#include <chrono>
#include <functional>
#include <type_traits>

#include "farm/image/image.h"

namespace worker {

// A finished frame on world rank 0: its index (frame of the whole video, or
// view of the task), the frame, and whether it is the run's last. The job
// asks due() before it makes a frame only for the preview (a samples task's
// recoloured view): a preview the throttle would drop costs nothing.
class FrameDoneCallback {
 public:
  using Take = std::function<void(int index, const farm::ImageRGB8& frame, bool last)>;
  using Due = std::function<bool(bool last)>;
  FrameDoneCallback() = default;
  template <class F, class = std::enable_if_t<std::is_invocable_v<F&, int, const farm::ImageRGB8&, bool>>>
  FrameDoneCallback(F take) : take_(std::move(take)) {}  // every frame is due
  FrameDoneCallback(Due due, Take take) : due_(std::move(due)), take_(std::move(take)) {}
  explicit operator bool() const { return bool(take_); }
  bool due(bool last) const { return take_ && (!due_ || due_(last)); }
  void operator()(int index, const farm::ImageRGB8& frame, bool last) const { take_(index, frame, last); }

 private:
  Due due_;
  Take take_;
};

class PreviewThrottle {
 public:
  using Sink = std::function<void(int index, farm::ImageRGB8 preview)>;
  explicit PreviewThrottle(Sink sink, double intervalSeconds = 1.0) : sink_(std::move(sink)), interval_(intervalSeconds) {}
  // Whether frameDone(.., last) would take a frame now.
  bool due(bool last) const;
  void frameDone(int index, const farm::ImageRGB8& frame, bool last);
  int taken() const { return taken_; }

 private:
  using Clock = std::chrono::steady_clock;
  Sink sink_;
  std::chrono::duration<double> interval_;
  Clock::time_point lastTaken_{};
  bool any_ = false;
  int taken_ = 0;
};

}  // namespace worker
