#include "worker/jobs/job_estimate.h"

#include <mpi.h>

#include <cstdio>
#include <fstream>
#include <memory>

#include "farm/animation/keyframe_path.h"
#include "farm/core/atomic_file.h"
#include "farm/render/frame_setup.h"
#include "farm/samples/sample_layout.h"
#include "worker/groups/job_groups.h"
#include "worker/groups/render_groups.h"
#include "worker/jobs/job_accuracy.h"
#include "worker/jobs/job_preflight.h"
#include "worker/jobs/samples_job.h"
#include "worker/run/failure.h"

namespace worker {

namespace {

// The job's outputs as the pilot sees them, and how many of them the pilot takes.
struct JobOutputs {
  std::vector<FrameRequest> requests;
  bool maps = false;
  int pilotViews = 1;
};

JobOutputs outputsOf(const farm::JobSpec& job, const farm::VolumeSource& source) {
  JobOutputs o;
  switch (job.kind) {
    case farm::JobKind::Image: {
      const farm::Keyframe& k = job.keyframes.front();
      o.requests.push_back({farm::viewOf(k), k.time, k.ranges, -1, job.image.width, job.image.height});
      break;
    }
    case farm::JobKind::Video:
      for (const farm::FrameParams& f : farm::interpolateFrames(job))
        o.requests.push_back({f.view, f.time, f.ranges, -1, job.video.width, job.video.height});
      o.pilotViews = 3;  // as video_job.cpp's pilot
      break;
    case farm::JobKind::Samples:
      o.requests = sampleViews(farm::makeSampleLayout(job, source.timesteps()));
      o.maps = true;
      o.pilotViews = 4;  // as samples_job.cpp's pilot
      break;
  }
  return o;
}

void writeText(const std::string& output, const std::string& text) {
  if (output.empty()) {
    std::fputs(text.c_str(), stdout);
    std::fflush(stdout);
    return;
  }
  farm::AtomicFile f(output);
  {
    std::ofstream o(f.tempPath());
    o << text;
    if (!o) throw std::runtime_error("cannot write " + f.tempPath());
  }
  f.commit();
}

}  // namespace

int runEstimateOrAbort(const farm::JobSpec& job, const std::string& output, bool json) {
  installTerminateHandler();
  const auto prepared = prepareJob(job, "", MPI_COMM_WORLD);
  if (!prepared) return kUserErrorExitCode;
  const std::shared_ptr<const farm::VolumeSource> source = *prepared;
  return runRankGuarded([&]() -> int {
    int ranks = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    const int groupSize = job.kind == farm::JobKind::Image ? ranks
                          : job.kind == farm::JobKind::Samples && job.samples.depth
                              ? 1
                              : resolveGroupSize(job, *source, MPI_COMM_WORLD);
    RenderGroups groups(MPI_COMM_WORLD, groupSize);
    FrameRenderer renderer(groups.group(), job, source);
    const JobOutputs outputs = outputsOf(job, *source);
    GroupPilot pilot(
        renderer, job, [&](int i) { return outputs.requests[size_t(i)]; }, int(outputs.requests.size()), outputs.maps);
    if (groups.groupIndex() != 0) {  // the other groups wait for the table (as a job's would for its pilot)
      MPI_Barrier(MPI_COMM_WORLD);
      return 0;
    }
    // The views a job's pilot takes (video_job.cpp, samples_job.cpp).
    const std::vector<int> views =
        job.kind == farm::JobKind::Video
            ? videoPilotFrames(outputs.requests, source->timesteps(), job.effects.timeBlend, outputs.pilotViews)
        : job.kind == farm::JobKind::Samples
            ? spreadViews(farm::makeSampleLayout(job, source->timesteps()).views(), outputs.pilotViews)
            : std::vector<int>{0};
    farm::EstimateOptions o = estimateOptions(job, views, int(outputs.requests.size()), groups.groupCount());
    o.quality = job.quality;  // the whole table, not the job's setting alone
    o.checksFollow = true;    // every row's order and streams
    const farm::AccuracyTable table = farm::estimateAccuracy(pilot, o);
    if (groups.worldRank() == 0) {
      // The job's time: the target's choice, else the job's own setting.
      const farm::CandidateEstimate* row = table.choice() ? table.choice() : table.find(farm::settingOf(job.quality));
      const double jobSeconds = row ? row->seconds : -1;
      writeText(output, json ? farm::estimateJson(table, jobSeconds) : farm::estimateText(table, jobSeconds));
    }
    MPI_Barrier(MPI_COMM_WORLD);
    return 0;
  });
}

}  // namespace worker
