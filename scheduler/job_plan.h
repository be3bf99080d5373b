// A job split into tasks (docs/scheduler.md, "Jobs become tasks"):
//   image   - one task;
//   video   - chunks of consecutive frames (farm-render --frames A-B), then an
//             assemble task that joins the segments;
//   samples - chunks of consecutive time steps (--timesteps A-B), then an
//             assemble task that merges the sample sets.
// A job of one chunk is one task that writes the result itself.
//
// The automatic chunk aims at tasks of about `taskSeconds` on `ranks` ranks:
// a frame (or a time step's views) costs about
//   pixels x 0.25 x resolution / step samples   (a quarter of the rays cross
//   a volume of `resolution` voxels, one sample per step)
// times 2 with time blending or shading each, at `samplesPerSecond` per rank.
// It is a rough guess on purpose: the point is minutes, not seconds or hours.
#pragma once

#include <string>
#include <vector>

#include "farm/job/job_spec.h"
#include "scheduler/job_store.h"

namespace scheduler {

struct PlanSettings {
  int chunk = 0;  // frames or time steps per task; 0: automatic
  int ranks = 2;  // per render task
  double taskSeconds = 60;
  double samplesPerSecond = 20e6;
};

struct JobPlan {
  std::string kind, unit, result;  // result: the file or folder name in the job's folder
  int total = 0;                   // frames, views or images
  int chunk = 0;                   // frames or time steps per render task
  std::vector<NewTask> tasks;
};

JobPlan planJob(const farm::JobSpec& job, const PlanSettings& settings);
// Not the job but its accuracy estimate (farm-render --estimate): one task on
// settings.ranks ranks, kind "estimate", the result NAME-estimate.json (or .txt).
JobPlan planEstimate(const farm::JobSpec& job, const PlanSettings& settings, bool json);

// The automatic chunk for items of `samplesPerItem` each.
int automaticChunk(double samplesPerItem, const PlanSettings& settings, int items);
// Rough ray samples of one frame (or one view of one curve) of `width` x `height`.
double samplesPerImage(const farm::JobSpec& job, int width, int height);

// A job name safe as a file name: [A-Za-z0-9._-], at most 64 characters.
std::string safeName(const std::string& name);

}  // namespace scheduler
