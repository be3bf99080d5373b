// The live previews (docs/scheduler.md, "Live preview"): the latest small PNG
// that a job's farm-render (any of its tasks) sent with its progress, kept in
// memory only (a restarted scheduler has none until the next one arrives) and
// for a bounded number of jobs, the least recently updated forgotten first.
#pragma once

#include <cstdint>
#include <map>
#include <optional>

#include "proto/volfarm.pb.h"

namespace scheduler {

class JobPreviews {
 public:
  static constexpr size_t kMaxJobs = 64;        // ~100 kB each at most: a few MB in all
  static constexpr size_t kMaxPngBytes = 1 << 20;  // a larger one is refused (a 320-wide PNG is far smaller)

  // Keeps it as the job's latest and numbers it; false (and nothing kept) when it is no preview.
  bool put(int64_t job, const volfarm::wire::FramePreview& preview);
  // 0: none yet.
  uint64_t seq(int64_t job) const;
  // The latest when it is newer than `after`.
  const volfarm::wire::FramePreview* newerThan(int64_t job, uint64_t after) const;
  // Sets status.preview_seq, and status.preview when `wanted` and newer than `after`.
  void describe(int64_t job, volfarm::wire::JobStatus& status, bool wanted, uint64_t after) const;

 private:
  struct Kept {
    uint64_t seq = 0;
    volfarm::wire::FramePreview preview;
  };
  std::map<int64_t, Kept> kept_;
  uint64_t nextSeq_ = 1;  // one sequence for all jobs: a number never comes back for a job
};

}  // namespace scheduler
