// The time steps a FrameRenderer holds, and the one it loads ahead.
//
// A step is loaded when a frame needs it (the frame waits), or ahead of time
// on a background thread while frames render (prefetch), so that a
// time-series video is bound by rendering, not loading. The background thread
// calls only the load function: no MPI (MPI is funneled to the thread that
// renders). Its TBB work runs in a low-priority arena and the thread itself at
// a lower OS priority, so render tasks come first and loading takes the
// cycles rendering leaves (compositing, encoding, waits).
//
// Memory: at most `keep` steps are held, the one loading included (the least
// recently used goes before a load on demand); a prefetch first drops the
// steps the current frame does not use, so it adds one step to what a frame
// needs (worker/groups/memory_model.h).
// Steps are held per region of voxels (a rank's box plus ghost layer): a
// step loaded for another region is another entry.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <list>
#include <memory>
#include <optional>
#include <vector>

#include "farm/volume/brick_volume.h"

namespace worker {

struct StepLoadStats {
  uint64_t loads = 0;            // steps loaded (started), ahead of time or not
  uint64_t prefetched = 0;       // of which started ahead of time
  uint64_t prefetchUnused = 0;   // loaded ahead but dropped before any frame used them
  double loadSeconds = 0;        // wall time of the loads that finished
  double waitSeconds = 0;        // of which frames waited for (loads on demand, unfinished prefetches)
  double hiddenSeconds = 0;      // of the prefetches frames used: the loading they did not wait for
};

class TimeStepCache {
 public:
  using Volume = std::shared_ptr<const farm::BrickVolume>;
  using Load = std::function<Volume(int step, const farm::Bounds3i& region)>;

  TimeStepCache(Load load, size_t keep);
  // Steps held at most (at least 1); fewer than held now drops the oldest.
  void setKeep(size_t keep);
  size_t keep() const { return keep_; }
  ~TimeStepCache();  // waits for a load in flight
  TimeStepCache(const TimeStepCache&) = delete;
  TimeStepCache& operator=(const TimeStepCache&) = delete;

  // The step's volume: held, prefetched (waiting for it if it is still
  // loading), or loaded now. A load's exception comes out here.
  Volume get(int step, const farm::Bounds3i& region);
  // Starts loading `step` in the background unless it is held or a load is
  // in flight. Held steps not in `inUse` are dropped first.
  void prefetch(int step, const farm::Bounds3i& region, const std::vector<int>& inUse);
  bool holds(int step, const farm::Bounds3i& region) const;
  bool loading() const { return flight_.has_value(); }
  // The largest volume loaded so far (0 before the first).
  size_t largestStepBytes() const { return largest_; }
  const StepLoadStats& stats() const { return stats_; }

 private:
  struct Entry {
    int step;
    farm::Bounds3i region;
    Volume volume;
    bool prefetched = false, used = false;
    double seconds = 0, waited = 0;  // its load's wall time, and how long frames waited for it
  };
  struct Loaded {
    Volume volume;
    double seconds = 0;
  };
  struct Flight {
    int step;
    farm::Bounds3i region;
    std::future<Loaded> result;
  };
  std::list<Entry>::iterator find(int step, const farm::Bounds3i& region);
  void land(double waitedSeconds);  // the flight's result into the held steps
  void insert(Entry e);
  void drop(std::list<Entry>::iterator it);

  Load load_;
  size_t keep_;
  std::list<Entry> held_;  // most recent first
  std::optional<Flight> flight_;
  size_t largest_ = 0;
  StepLoadStats stats_;
};

}  // namespace worker
