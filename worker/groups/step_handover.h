// A video's first frame renders on all ranks of its task before the render
// groups take the rest (video_job.cpp): two renderers, one after the other,
// over the same source. Where a rank's region is the same in both (a group
// of one rank, and the whole volume under the balancer when it fits: the
// usual case), a step one of them loaded is handed to the other instead of
// loaded again. This source holds the steps of `region` loaded through it,
// at most `keep` of them (the least recent goes), until release().
#pragma once

#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "farm/volume/volume_source.h"

namespace worker {

class StepHandover : public farm::VolumeSource {
 public:
  explicit StepHandover(std::shared_ptr<const farm::VolumeSource> inner) : inner_(std::move(inner)) {}

  // From now on the steps of `region` are held, up to `keep` of them.
  void hold(const farm::Bounds3i& region, size_t keep);
  // Drops them and holds no more (local: no MPI).
  void release();

  int timesteps() const override { return inner_->timesteps(); }
  const farm::VolumeInfo& info() const override { return inner_->info(); }
  std::shared_ptr<const farm::BrickVolume> load(int step, const farm::Bounds3i& region) const override;
  // Computed once for both renderers.
  std::vector<float> brickWeights() const override;
  std::vector<std::string> warnings() const override { return inner_->warnings(); }

 private:
  const std::shared_ptr<const farm::VolumeSource> inner_;
  mutable std::mutex mutex_;
  std::optional<farm::Bounds3i> region_;
  size_t keep_ = 0;
  mutable std::list<std::pair<int, std::shared_ptr<const farm::BrickVolume>>> held_;  // most recent first
  mutable std::optional<std::vector<float>> weights_;
};

}  // namespace worker
