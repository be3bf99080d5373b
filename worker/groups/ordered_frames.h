// Frames that render groups finish out of order, written in order: a reorder
// buffer in front of a sink (the video encoder on world rank 0).
#pragma once

#include <functional>
#include <map>

#include "farm/image/image.h"

namespace worker {

class OrderedFrames {
 public:
  explicit OrderedFrames(std::function<void(int, const farm::ImageRGB8&)> sink) : sink_(std::move(sink)) {}
  // Takes frame `index`; passes on every frame that is now next in order.
  void add(int index, farm::ImageRGB8 frame);
  int written() const { return next_; }
  size_t waiting() const { return pending_.size(); }

 private:
  std::function<void(int, const farm::ImageRGB8&)> sink_;
  std::map<int, farm::ImageRGB8> pending_;
  int next_ = 0;
};

}  // namespace worker
