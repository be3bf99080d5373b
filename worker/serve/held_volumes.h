// The volumes a warm session keeps from task to task: one source per dataset,
// and every time-step region a task loaded, for the next task that asks for
// it (on the same ranks and layout the regions are the same). Least recently
// used first out when the held bytes pass the budget.
//
// Data changed on disk: before every task each dataset's files are stamped
// again (farm/job/dataset_identity.h: size, modification time, inode, and a
// content hash for small files); a source whose stamp changed is dropped with its steps, so the task
// reads the new data. Generated datasets have no files: they never change.
#pragma once

#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "farm/job/job_spec.h"
#include "farm/volume/volume_source.h"

namespace worker {

struct HeldStats {
  uint64_t stepHits = 0, stepLoads = 0, sourcesMade = 0, sourcesChanged = 0, evicted = 0;
};

class HeldVolumes {
 public:
  explicit HeldVolumes(uint64_t budgetBytes) : budget_(budgetBytes) {}
  HeldVolumes(const HeldVolumes&) = delete;
  HeldVolumes& operator=(const HeldVolumes&) = delete;

  // The dataset's source: held (when its files did not change) or made now.
  // Its load() answers from the held steps first. Thread-safe (prefetch loads).
  std::shared_ptr<const farm::VolumeSource> source(const farm::DatasetSpec& dataset);
  uint64_t heldBytes() const;
  HeldStats stats() const;

 private:
  class Source;
  struct Step {
    std::string key;
    int step;
    farm::Bounds3i region;
    std::shared_ptr<const farm::BrickVolume> volume;
    uint64_t bytes;
  };
  struct Held {
    std::string stamp;
    std::shared_ptr<const farm::VolumeSource> source;
  };
  std::shared_ptr<const farm::BrickVolume> find(const std::string& key, int step, const farm::Bounds3i& region);
  void keep(const std::string& key, int step, const farm::Bounds3i& region, std::shared_ptr<const farm::BrickVolume> v);
  void dropSteps(const std::string& key);

  const uint64_t budget_;
  mutable std::mutex mutex_;
  std::map<std::string, Held> sources_;  // by datasetKey
  std::list<Step> steps_;                // most recently used first
  uint64_t bytes_ = 0;
  HeldStats stats_;
};

}  // namespace worker
