#include "worker/groups/step_handover.h"

namespace worker {

void StepHandover::hold(const farm::Bounds3i& region, size_t keep) {
  std::lock_guard<std::mutex> lock(mutex_);
  region_ = region;
  keep_ = keep;
}

void StepHandover::release() {
  std::lock_guard<std::mutex> lock(mutex_);
  region_.reset();
  held_.clear();
}

std::shared_ptr<const farm::BrickVolume> StepHandover::load(int step, const farm::Bounds3i& region) const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!region_ || !(*region_ == region)) return inner_->load(step, region);
    for (auto it = held_.begin(); it != held_.end(); ++it)
      if (it->first == step) {
        held_.splice(held_.begin(), held_, it);
        return it->second;
      }
  }
  // Loaded outside the lock (a prefetch may load beside the frame's own).
  std::shared_ptr<const farm::BrickVolume> v = inner_->load(step, region);
  std::lock_guard<std::mutex> lock(mutex_);
  if (region_ && *region_ == region) {
    held_.emplace_front(step, v);
    while (held_.size() > keep_) held_.pop_back();
  }
  return v;
}

std::vector<float> StepHandover::brickWeights() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!weights_) weights_ = inner_->brickWeights();
  return *weights_;
}

}  // namespace worker
