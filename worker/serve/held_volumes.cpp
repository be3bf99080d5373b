#include "worker/serve/held_volumes.h"

#include "farm/io/dataset_source.h"
#include "farm/job/dataset_identity.h"

namespace worker {

// A held dataset's source: geometry from the source it wraps (made once),
// voxels from the held steps when they are there.
class HeldVolumes::Source : public farm::VolumeSource {
 public:
  Source(HeldVolumes& owner, std::string key, std::shared_ptr<const farm::VolumeSource> inner)
      : owner_(owner), key_(std::move(key)), inner_(std::move(inner)) {}
  int timesteps() const override { return inner_->timesteps(); }
  const farm::VolumeInfo& info() const override { return inner_->info(); }
  std::shared_ptr<const farm::BrickVolume> load(int step, const farm::Bounds3i& region) const override {
    if (auto held = owner_.find(key_, step, region)) return held;
    auto v = inner_->load(step, region);
    owner_.keep(key_, step, region, v);
    return v;
  }
  std::vector<float> brickWeights() const override {
    std::lock_guard<std::mutex> lock(weightsMutex_);
    if (!weights_) weights_ = inner_->brickWeights();
    return *weights_;
  }
  std::vector<std::string> warnings() const override { return inner_->warnings(); }

 private:
  HeldVolumes& owner_;
  const std::string key_;
  const std::shared_ptr<const farm::VolumeSource> inner_;
  mutable std::mutex weightsMutex_;
  mutable std::optional<std::vector<float>> weights_;
};

std::shared_ptr<const farm::VolumeSource> HeldVolumes::source(const farm::DatasetSpec& dataset) {
  const std::string key = farm::datasetKey(dataset), stamp = farm::datasetStamp(dataset);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = sources_.find(key);
    if (it != sources_.end() && it->second.stamp == stamp) return it->second.source;
    if (it != sources_.end()) {
      ++stats_.sourcesChanged;
      sources_.erase(it);
      dropSteps(key);
    }
  }
  // Made outside the lock: opening a series reads every file's header.
  auto made = std::make_shared<Source>(*this, key, farm::makeVolumeSource(dataset));
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.sourcesMade;
  sources_[key] = {stamp, made};
  return made;
}

std::shared_ptr<const farm::BrickVolume> HeldVolumes::find(const std::string& key, int step,
                                                           const farm::Bounds3i& region) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = steps_.begin(); it != steps_.end(); ++it)
    if (it->step == step && it->region == region && it->key == key) {
      steps_.splice(steps_.begin(), steps_, it);
      ++stats_.stepHits;
      return steps_.front().volume;
    }
  return nullptr;
}

void HeldVolumes::keep(const std::string& key, int step, const farm::Bounds3i& region,
                       std::shared_ptr<const farm::BrickVolume> v) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.stepLoads;
  if (!v) return;
  const uint64_t bytes = v->memoryBytes();
  if (bytes > budget_) return;  // never held: it alone passes the budget
  for (const Step& s : steps_)
    if (s.step == step && s.region == region && s.key == key) return;  // two loads raced: one is held
  steps_.push_front({key, step, region, std::move(v), bytes});
  bytes_ += bytes;
  while (bytes_ > budget_ && !steps_.empty()) {
    bytes_ -= steps_.back().bytes;
    steps_.pop_back();
    ++stats_.evicted;
  }
}

void HeldVolumes::dropSteps(const std::string& key) {
  for (auto it = steps_.begin(); it != steps_.end();)
    if (it->key == key) {
      bytes_ -= it->bytes;
      it = steps_.erase(it);
    } else {
      ++it;
    }
}

uint64_t HeldVolumes::heldBytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_;
}

HeldStats HeldVolumes::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace worker
