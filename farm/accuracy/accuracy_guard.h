// Every output's error, checked as it renders (docs/accuracy.md): a job's
// frames or views go through one guard per render group, which checks each
// output before it renders (checkFrame: two small renders of the same view)
// and, when a target is set and the check misses it by more than 1 dB, goes
// one step finer on the ladder (down to its finest, 1/8, never a step the job file sets
// itself); later outputs keep the finer step. The caller then renders the
// output with setting().
//
// The check's pair (h, 2h) is cheap but its Richardson limit is as far from
// the converged render as the output is; the pilot's estimate of the same
// view, from a finer pair, is not. So the pilot calibrates the checks: on
// pilot view 0, the difference between its estimate and the check's
// (calibrateChecks) goes with the summary to every group and is added to
// every check (the statistics say how large it was). Every group and every
// chunk of a job calibrates on the same view, so a view's estimate does not
// depend on how the job was split.
#pragma once

#include <cmath>
#include <optional>
#include <utility>
#include <vector>

#include "farm/accuracy/accuracy_estimate.h"
#include "farm/accuracy/estimate_report.h"

namespace farm {

// The checks render at a 16th of the output's side (at least 32 pixels on the
// shorter one), the pilot at an eighth (EstimateOptions): a check is two or
// three small renders per checked output, the bulk of the estimate's work on
// a long video, and the calibration on a pilot view (at the checks' own size)
// takes out what the smaller size shifts (bench/video_checks.sh).
constexpr int kCheckReduction = 16;

// The checked views around view v of a closed ring of n views checked every
// `stride`-th: {v, v} when v is checked, else the one before it and the next
// (view 0 after the last).
std::pair<int, int> checkedAround(int v, int n, int stride);

// What the guards of a job need of its pilot (the same on every rank).
struct PilotSummary {
  QualitySetting setting;  // the choice, or the job's own setting
  double order[2] = {2, 2};
  double terminationRatio = 1;
  std::vector<std::pair<int, double>> viewPsnr;  // the pilot's estimate of `setting`, per pilot view
  double p999 = 0;                               // its worst 99.9th percentile
  bool fellBack[2] = {false, false};
  bool orderSkipped[2] = {false, false};  // OrderCheck::skipped
  double calibration = std::nan("");  // dB added to the checks (calibrateChecks); NaN: none
  // As doubles, for a broadcast (and back).
  std::vector<double> pack() const;
  static PilotSummary unpack(const std::vector<double>& v);
};
// The summary of `table` for `setting` (its row's estimate per pilot view).
PilotSummary summaryOf(const AccuracyTable& table, const QualitySetting& setting);
// The checks' calibration: on pilot view `view` (the pilot's first) at the
// summary's setting, the pilot's estimate minus the check's (0 when either is
// not finite). Renders like the checks (collective where the renderer is:
// every rank passes the same view and setting); the value is the root's.
double calibrateChecks(PilotRenderer& checker, const PilotSummary& pilot, int view, int reduction = kCheckReduction,
                       int minSide = 32);

class AccuracyGuard {
 public:
  AccuracyGuard(const QualitySpec& job, const PilotSummary& pilot, int reduction = kCheckReduction, int minSide = 32);

  const QualitySetting& setting() const { return setting_; }
  // Checks output `view` at the current setting, finer while it misses the
  // target; returns what the output will say of its error once rendered with setting().
  OutputAccuracy check(PilotRenderer& checker, int view);

  // An output between two checked ones (`a` and `b`, which check() returned)
  // that is not checked itself: the worse of their estimates, rendered with
  // setting() (which later checks only make finer). A samples job checks every
  // worker::kSampleCheckStride-th view of a ring this way (bench_sample_checks
  // measures it against every view's own error).
  OutputAccuracy between(const OutputAccuracy& a, const OutputAccuracy& b);

  const OutputAccuracy& total() const { return total_; }
  double checkSeconds() const { return checkSeconds_; }
  double checkCpuSeconds() const { return checkCpu_; }
  int finerSteps() const { return finer_; }
  std::optional<double> calibration() const { return offset_; }

 private:
  QualitySpec job_;
  PilotSummary pilot_;
  QualitySetting setting_;
  CheckOptions check_;
  std::optional<double> offset_;  // pilot's estimate - check's, dB
  OutputAccuracy total_;
  double checkSeconds_ = 0, checkCpu_ = 0;
  int finer_ = 0;
};

}  // namespace farm
