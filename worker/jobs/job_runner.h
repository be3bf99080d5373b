// Runs one job on all ranks of MPI_COMM_WORLD: the image, video or sample
// job of the job file, on render groups, with the output written by world
// rank 0 atomically.
#pragma once

#include <functional>
#include <string>

#include "farm/core/progress.h"
#include "farm/job/job_spec.h"
#include "worker/jobs/job_preflight.h"
#include "worker/jobs/video_job.h"
#include "worker/report/frame_preview.h"

namespace worker {

// What a scheduler task changes in a run (worker/run/task_cli.h has the
// command line): one segment of a video, and who hears about progress.
struct TaskOptions {
  FrameSpan frames;               // video jobs; the default is the whole video
  farm::ProgressCallback progress;  // on world rank 0, besides the log
  // On world rank 0: each finished video frame or samples view (a scheduler's
  // live preview, worker/report/frame_preview.h); image jobs have none.
  FrameDoneCallback frameDone;
  VolumeProvider volumes;         // empty: farm::makeVolumeSource
  PilotKeeping pilots;            // a warm session's: the job's pilot kept for its later tasks
  // On world rank 0 when the job is done: its estimated error
  // (farm::accuracyTag), for a scheduler's reporter.
  std::function<void(const std::string&)> accuracy;
  // Samples jobs: the job's own time steps when --timesteps narrowed them
  // (the accuracy pilot spreads over the whole job's views, as every task's).
  int jobFirstTimestep = -1, jobLastTimestep = -1;
};

// Returns the process exit code: 0 on success, 2 (kUserErrorExitCode) when a
// check before rendering refused the job (job_preflight.h: one error line, the
// same verdict on every rank, no abort). A failure on any rank while the job
// runs is logged with the rank and ends the whole job through MPI_Abort
// (never a hang).
int runJobOrAbort(const farm::JobSpec& job, const std::string& output, const TaskOptions& task = {});

}  // namespace worker
