// A job's accuracy on the farm (docs/accuracy.md, "Accuracy on request"):
// the pilot before work through render group 0, the target's choice (or the
// refusal of a target no setting reaches, before any output is rendered), the
// check of every output through its own group, and the figures that the
// statistics, the samples manifest and the video carry. The estimate itself
// is farm/accuracy/ over the renderer's public API; this is its MPI side.
#pragma once

#include <mpi.h>

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "farm/accuracy/accuracy_estimate.h"
#include "farm/accuracy/accuracy_guard.h"
#include "farm/accuracy/estimate_report.h"
#include "farm/render/render_stats.h"
#include "worker/groups/frame_renderer.h"
#include "worker/jobs/pilot_memory.h"

namespace worker {

// The estimate's renderer over one render group: view i is request(i) (an
// output of the job at its full size) rendered at any size and setting. Its
// renders are collective over the group and counted apart from the job's.
class GroupPilot : public farm::PilotRenderer {
 public:
  GroupPilot(FrameRenderer& renderer, const farm::JobSpec& job, std::function<FrameRequest(int)> request, int views,
             bool maps);

  int views() const override { return views_; }
  std::pair<int, int> size(int view) const override;
  farm::PilotRender render(int view, int width, int height, const farm::QualitySetting& setting) override;
  farm::StepBound stepBound(int view) override;
  bool root() const override { return renderer_.groupRank() == 0; }
  double agree(double rootValue) override;

  // The request of an output rendered with `setting`.
  FrameRequest request(int view, const farm::QualitySetting& setting) const;
  const farm::RenderStats& stats() const { return stats_; }  // the estimate's renders on this rank
  // This rank's own CPU seconds in the estimate's renders and step bounds (its
  // share of the work, where a render's cpuSeconds is the group's busiest rank's).
  double cpuSeconds() const { return cpu_; }
  // Wall seconds of the job's own loading that the estimate's renders waited for (not the estimate's).
  double prepareSeconds() const { return prepareSeconds_; }
  // Whether its renders' CPU is only the estimate's cost, not a measure that
  // ranks settings (a target's pilot's is): then they wait for the group's
  // slowest rank asleep (FrameRequest::waitAsleep) and skip by whole bricks
  // (FrameRequest::wholeBrickReach, which marches more samples than the job's
  // own renders would). Off at first.
  void costOnly(bool on) { costOnly_ = on; }

 private:
  void prepare(int view);  // the job's own loading for `view`, once per view in a row

  FrameRenderer& renderer_;
  const farm::JobSpec& job_;
  std::function<FrameRequest(int)> request_;
  int views_;
  bool maps_;
  bool costOnly_ = false;
  farm::RenderStats stats_;
  double cpu_ = 0, prepareSeconds_ = 0;
  int prepared_ = -1;      // the view prepare() last loaded for
  int gradientStep_ = -1;  // the time step of gradients_ (and of bound_)
  bool boundKnown_ = false;
  farm::StepBound bound_;  // the last view's, for its ranges
  std::vector<farm::RangeSpec> boundRanges_;
  std::vector<float> gradients_;
  std::shared_ptr<const farm::BrickVolume> gradientVolume_;
};

// A target no setting reaches: thrown on every rank alike, before work.
class TargetUnreachable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The pilot's outcome, the same on every rank of the world.
struct JobQuality {
  farm::PilotSummary pilot;                  // the setting the outputs start from, and what the guards need
  std::optional<farm::AccuracyTable> table;  // complete on world rank 0
  double pilotSeconds = 0;
  bool kept = false;  // taken from an earlier task of the job in this session (pilot_memory.h): nothing rendered
};

// How many views the pilot renders: `withTarget` where a target chooses the
// setting (the choice takes the worst of them); one where the job sets its
// own, since the pilot then only measures the order and calibrates the checks,
// and the checks estimate the outputs.
int pilotViewCount(const farm::JobSpec& job, int withTarget);
// The pilot views of `outputs` outputs: up to `count` spread evenly (their middles).
std::vector<int> spreadViews(int outputs, int count);
// A video's pilot frames: up to `count` spread over the frames that sample
// the first frame's time steps (the pilot loads no step the video would not
// load first anyway; the checks see every frame's own).
std::vector<int> videoPilotFrames(const std::vector<FrameRequest>& frames, int timesteps, bool timeBlend, int count);

// Collective over `world`. Runs the pilot through `pilot` (non-null on the
// ranks of the group that runs it, with world rank 0 among them; null
// elsewhere) over `views` (`outputs` outputs in all, rendered by
// `parallelRenders` groups at once), and gives every rank the choice: a
// target's cheapest setting, or the job's own (also the estimate of a job
// without a target). Throws TargetUnreachable on every rank when no setting
// reaches the target. A job with estimate="false" renders as it says, without a pilot.
// With `keeping`, an outcome kept under its key on every rank is taken
// instead of a pilot, and a new one is kept there.
JobQuality decideQuality(const farm::JobSpec& job, GroupPilot* pilot, MPI_Comm world, const std::vector<int>& views,
                         int outputs, int parallelRenders, const PilotKeeping& keeping = {});

// The options an estimate of `job` runs with (a job without a target: its own setting alone).
farm::EstimateOptions estimateOptions(const farm::JobSpec& job, const std::vector<int>& views, int outputs,
                                      int parallelRenders);

// What this rank's guard and pilot cost and found; world rank 0 gets every
// group root's merged (collective over `world`).
struct AccuracyReport {
  farm::OutputAccuracy total;
  double pilotSeconds = 0, checkSeconds = 0;
  bool pilotKept = false;  // JobQuality::kept
  int finerSteps = 0;
  std::optional<double> calibration;  // dB added to the checks (the pilot's against the check's)
  farm::OrderCheck order[2];
  // The estimate's work against the job's, summed over the ranks: CPU seconds
  // (the estimate's within the job's whole process time, loading and encoding
  // included) and samples (the job's own renders apart from the estimate's).
  // Unlike wall seconds, other work on the machine hardly moves these.
  double estimateCpuSeconds = 0, jobCpuSeconds = 0;
  double estimateSamples = 0, jobSamples = 0;
};
// This rank's report: its guard's outputs and checks, the pilot's cost and
// order, and the work (its estimate's against the job's: `jobCpuSeconds` of
// this rank's process since the job started, `jobSamples` of its renders).
AccuracyReport reportOf(const farm::AccuracyGuard& guard, const JobQuality& quality, const GroupPilot& checker,
                        double jobCpuSeconds, uint64_t jobSamples);
AccuracyReport gatherAccuracy(const AccuracyReport& mine, bool groupRoot, MPI_Comm world);

// The statistics lines: "estimated psnr ..." and how the estimate went (its
// cost against `renderSeconds`, the order, the calibration).
std::string accuracyStatistics(const AccuracyReport& report, double renderSeconds);

}  // namespace worker
