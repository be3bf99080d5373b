// Progress of a job: what farm-render logs and what the scheduler forwards to
// clients. Reported by the rank that writes the output (world rank 0).
#pragma once

#include <functional>
#include <string>

namespace farm {

struct Progress {
  std::string stage;       // "render", "encode", ...
  int done = 0, total = 0;  // frames or views
  double elapsedSeconds = 0;
  double etaSeconds = -1;   // < 0: unknown yet
};

using ProgressCallback = std::function<void(const Progress&)>;

// Tracks done / total and estimates the remaining time from the mean so far.
class ProgressMeter {
 public:
  ProgressMeter(std::string stage, int total, ProgressCallback callback);
  void advance(int n = 1);  // reports after every step
  const Progress& progress() const { return p_; }

 private:
  Progress p_;
  ProgressCallback callback_;
  double start_;
};

// The default reporter: one log line per report, at most every `seconds`, and the last.
ProgressCallback logProgress(double seconds = 2.0);

}  // namespace farm
