// The sample-image job (the "object movie", docs/design.md "The two jobs"):
// for every time step and ring, the N opacity maps of each view packed three
// per JPEG strip, optional colour strips, and the manifest (farm/samples/).
//
// Work: a task is one (time step, ring) strip set (sampleTasks(), time-step
// major, so a group moving through the list moves forward in time and loads
// each step once). The frame queue (render_groups.h, runFrameQueue) hands the
// tasks to render groups (job_groups.h sizes them; groups of one rank when
// the job asks for depth layers, which need the whole ray in one rank); each
// group renders its task with renderSampleTask() and its root writes the strips.
//
// Output folder: written into a hidden staging folder beside it
// (".<name>.partial-<pid>"), renamed to its name when everything, manifests
// included, is written. A failed job leaves no partial output under the name
// (a killed one may leave the staging folder behind, never the name). An
// existing non-empty output folder is refused before any rendering: sample
// jobs never overwrite or mix with earlier results. Ranks must share the file
// system of the output folder (as on a cluster's scratch).
#pragma once

#include <cstdint>
#include <functional>
#include <utility>
#include <memory>
#include <string>
#include <vector>

#include "farm/core/progress.h"
#include "worker/report/frame_preview.h"
#include "farm/job/job_spec.h"
#include "farm/samples/sample_layout.h"
#include "farm/volume/volume_source.h"
#include "worker/groups/frame_renderer.h"
#include "worker/jobs/job_accuracy.h"

namespace worker {

struct SampleTask {
  int timestep = 0;  // dataset step number
  int ring = 0;      // index into layout.rings
};

// All tasks, time-step major (so a group moving through the list moves forward in time).
std::vector<SampleTask> sampleTasks(const farm::SampleLayout& layout);

struct SampleTaskResult {
  int views = 0;
  int files = 0;
  uint64_t bytes = 0;
  double renderSeconds = 0;  // all renders of the task's views
  double writeSeconds = 0;   // packing and encoding
  farm::OutputAccuracy accuracy;  // the task's views, checked (jobs with the estimate)
  // With keepLastView, on the writer: the task's last view as the explorer
  // first shows it (its colour view, or the curves recoloured in their default
  // colours at full opacity), for a live preview.
  farm::ImageRGB8 lastView;
};

// A samples job checks every this-many-th view of a ring (views 0, k, 2k, ...;
// the ring is closed: its last views lie between its last checked one and
// view 0), and a view between two checked ones takes the worse of their
// estimates (farm::AccuracyGuard::between). A check costs two or three small
// renders whatever their size; bench_sample_checks measures the strides
// against every view's own error, bench/estimate_cost.sh the cost.
constexpr int kSampleCheckStride = 2;

// A samples job's accuracy checks: its views go through the group's guard
// before they render (view numbers: sampleViews' order).
struct SampleChecks {
  farm::AccuracyGuard& guard;
  GroupPilot& checker;
  int firstView = 0;  // the task's first view
};

// Every view of the job, task after task: the pilot's and the checks' views.
std::vector<FrameRequest> sampleViews(const farm::SampleLayout& layout);

// Renders one task: every curve's opacity map of every view of the ring (and
// the colour view when the layout has colour strips), packs and writes the
// strips into `dir`. Collective over the renderer's group; its rank 0 writes.
SampleTaskResult renderSampleTask(FrameRenderer& renderer, const farm::JobSpec& job, const farm::SampleLayout& layout,
                                  const SampleTask& task, const std::string& dir, const SampleChecks* checks = nullptr,
                                  bool keepLastView = false);

// Collective over MPI_COMM_WORLD. Returns 0 on success, 2 when the job or the
// output folder is refused (the same on every rank; the reason is logged by
// world rank 0). Throws on a failure during rendering (runJobOrAbort aborts).
// `progress` counts views (all curves of one camera position) on world rank 0.
// `accuracy` hears the job's estimated error (farm::accuracyTag) on world rank 0.
// `jobTimesteps`: the whole job's time steps (first, last; -1: the job's own),
// when this run renders only some of them (a task): the accuracy pilot spreads
// over the whole job's views, so that every task estimates a view alike.
int runSamplesJob(const farm::JobSpec& job, const std::string& outDir, std::shared_ptr<const farm::VolumeSource> source,
                  const farm::ProgressCallback& progress = {},
                  const std::function<void(const std::string&)>& accuracy = {},
                  std::pair<int, int> jobTimesteps = {-1, -1}, const FrameDoneCallback& frameDone = {},
                  const PilotKeeping& keeping = {});

}  // namespace worker
