#include "worker/groups/ordered_frames.h"

#include <stdexcept>
#include <string>

namespace worker {

void OrderedFrames::add(int index, farm::ImageRGB8 frame) {
  if (index < next_ || pending_.count(index)) throw std::logic_error("frame " + std::to_string(index) + " delivered twice");
  pending_.emplace(index, std::move(frame));
  for (auto it = pending_.find(next_); it != pending_.end(); it = pending_.find(next_)) {
    sink_(next_, it->second);
    pending_.erase(it);
    ++next_;
  }
}

}  // namespace worker
