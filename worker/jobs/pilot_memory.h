// A warm session's memory of its jobs' accuracy pilots (docs/accuracy.md,
// "Chunks"): a video in chunks runs one task per chunk, and every chunk's
// pilot renders the same views of the whole video at the same settings, so a
// session keeps the outcome of a job's first pilot for the job's later tasks
// instead of rendering it again. The key names everything the pilot depends
// on: the job file (its path, which holds the scheduler's job id, and its
// bytes), the task's options but the span and the output, the dataset's
// files (datasetStamp: data rewritten on disk is a new key) and the ranks.
// A cold launch computes the same outcome, so the outputs stay the same.
#pragma once

#include <list>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "farm/accuracy/accuracy_guard.h"
#include "farm/job/job_spec.h"

namespace worker {

struct KeptPilotOutcome {
  farm::PilotSummary pilot;
  double pilotSeconds = 0;  // what the first task's pilot took
};

class PilotMemory {
 public:
  explicit PilotMemory(size_t capacity = 16) : capacity_(capacity) {}
  std::optional<KeptPilotOutcome> find(const std::string& key);  // and makes it the most recent
  void keep(const std::string& key, const KeptPilotOutcome& outcome);
  size_t size() const { return kept_.size(); }

 private:
  size_t capacity_;
  std::list<std::pair<std::string, KeptPilotOutcome>> kept_;  // most recently used first
};

// Where a job's pilot may be kept: a session's memory under the task's key
// (none: a cold launch, or a task the memory cannot name).
struct PilotKeeping {
  PilotMemory* memory = nullptr;
  std::string key;
};

// An option of farm-render's command line by its long name ("--frames"), and
// whether a value follows it.
struct OptionName {
  std::string name;
  bool takesValue = false;
};

// The key of a task of `job`: farm-render's command line `args` without the
// options that differ between one job's tasks (`perTask`: task_cli.h's
// perTaskOptions, -o, --frames, --segment, --timesteps, --report*, ...),
// the job file's path and bytes, the dataset's key and stamp, and the world's
// ranks. Empty when the job file cannot be read.
std::string pilotKey(const std::vector<std::string>& args, const farm::JobSpec& job, int ranks,
                     const std::vector<OptionName>& perTask);

}  // namespace worker
