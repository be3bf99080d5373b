#include "worker/jobs/job_runner.h"

#include <mpi.h>
#include <sched.h>
#include <unistd.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "farm/core/version.h"
#include "farm/image/image_io.h"
#include "farm/render/frame_setup.h"
#include "farm/io/dataset_source.h"
#include "farm/job/output_check.h"
#include "farm/overlay/job_overlays.h"
#include "worker/run/failure.h"
#include "worker/groups/frame_renderer.h"
#include "worker/groups/job_groups.h"
#include "worker/jobs/job_accuracy.h"
#include "worker/jobs/job_preflight.h"
#include "worker/jobs/samples_job.h"
#include "worker/jobs/video_job.h"

namespace worker {

namespace {

// The -o extension names the format (prepareJob refused any other extension).
void writeImage(const farm::JobSpec& job, const farm::PartialImage& img, const std::string& output) {
  switch (farm::imageFormatOfPath(output).value_or(job.image.format)) {
    case farm::ImageFormat::Png: farm::writePng(output, farm::toRGB8(img, job.image.background)); break;
    case farm::ImageFormat::Jpeg:
      farm::writeJpeg(output, farm::toRGB8(img, job.image.background), job.image.jpegQuality);
      break;
    case farm::ImageFormat::Raw: farm::writeRawRGBA(output, img); break;
  }
}

// Headed by the version that rendered them, so a log says what made its numbers.
void printStats(const char* what, const farm::RenderStats& s) {
  std::printf("render statistics (%s; volfarm %s):\n%s\n", what, farm::versionString().c_str(), s.table().c_str());
  std::fflush(stdout);
}

// The estimated error of the output and what the estimate cost, after the statistics.
void printAccuracy(const AccuracyReport& r, double renderSeconds) {
  std::printf("%s", accuracyStatistics(r, renderSeconds).c_str());
  std::fflush(stdout);
}

int runImage(const farm::JobSpec& job, const std::string& output, std::shared_ptr<const farm::VolumeSource> source,
             const TaskOptions& task) {
  const double cpuStart = farm::processCpuSeconds();
  FrameRenderer renderer(MPI_COMM_WORLD, job, source);
  const farm::Keyframe& k = job.keyframes.front();
  const FrameRequest image{farm::viewOf(k), k.time, k.ranges, -1, job.image.width, job.image.height};
  // The pilot (its one view is the image) chooses or estimates; the check is the output's estimate.
  GroupPilot pilot(renderer, job, [&](int) { return image; }, 1, false);
  // Without a target the image's setting is its own, known before the pilot:
  // it renders first, so the pilot's renders are what the estimate adds to a
  // warm process (the first render of a process, whichever it is, also pays
  // its threads' and pages' start). Not teaching the balancer, it leaves the
  // pilot the split it had before it: the same renders, the same estimate.
  std::optional<farm::PartialImage> first;  // a copy of the image: the pilot's renders reuse the frame's memory
  if (job.quality.estimate && !job.quality.targetPsnr) {
    FrameRequest own = pilot.request(0, farm::settingOf(job.quality));
    own.teaches = false;
    first = renderer.render(own);
  }
  const JobQuality quality = decideQuality(job, &pilot, MPI_COMM_WORLD, {0}, 1, 1);
  farm::AccuracyGuard guard(job.quality, quality.pilot);
  if (job.quality.estimate) guard.check(pilot, 0);
  farm::PartialImage& img = first ? *first : renderer.renderInPlace(pilot.request(0, guard.setting()));
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  AccuracyReport accuracy;
  if (job.quality.estimate)
    accuracy = gatherAccuracy(
        reportOf(guard, quality, pilot, farm::processCpuSeconds() - cpuStart, renderer.stats().samples), rank == 0,
        MPI_COMM_WORLD);
  if (rank == 0) {
    farm::RenderStats s = renderer.stats();
    s.overlayPixels += farm::JobOverlays(job, renderer.info()).paint(img, k.time, 0, k.ranges);
    const auto start = std::chrono::steady_clock::now();
    writeImage(job, img, output);
    s.encodeSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    spdlog::info("wrote {} ({}x{})", output, job.image.width, job.image.height);
    printStats("this rank", s);
    if (job.quality.estimate) {
      printAccuracy(accuracy, s.renderSeconds);
      if (task.accuracy) task.accuracy(farm::accuracyTag(accuracy.total));
    }
  }
  return 0;
}


// mpirun binds each rank to one core by default when there are few ranks:
// the renderer's threads then share that core. Say so, with the way out.
void warnIfBoundToFewCores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) != 0) return;
  const int mine = CPU_COUNT(&set);
  const long online = sysconf(_SC_NPROCESSORS_ONLN);
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int ranksOnNode = 1, nodeRank = 0;
  MPI_Comm_size(node, &ranksOnNode);
  MPI_Comm_rank(node, &nodeRank);
  MPI_Comm_free(&node);
  if (nodeRank == 0 && long(mine) * ranksOnNode < online)
    spdlog::warn("each rank may use {} of this node's {} cores ({} ranks here): run mpirun with --bind-to none, "
                 "or --map-by slot:PE={} to give every rank its share of cores for render threads",
                 mine, online, ranksOnNode, std::max<long>(1, online / ranksOnNode));
}

// The log's progress lines, and `extra` (a scheduler's reporter) when given.
farm::ProgressCallback withLog(const farm::ProgressCallback& extra) {
  farm::ProgressCallback log = farm::logProgress();
  if (!extra) return log;
  return [log, extra](const farm::Progress& p) {
    log(p);
    extra(p);
  };
}

// The job's kind, run (inside runRankGuarded).
int runJobKind(const farm::JobSpec& job, const std::string& output,
               const std::shared_ptr<const farm::VolumeSource>& source, const TaskOptions& task) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank == 0)  // every rank reads the same files: say it once
    for (const std::string& w : source->warnings()) spdlog::warn("{}", w);
  switch (job.kind) {
    case farm::JobKind::Image: return runImage(job, output, source, task);
    case farm::JobKind::Video: {
      const VideoJobResult r = runVideoJob(job, output, source, resolveGroupSize(job, *source, MPI_COMM_WORLD),
                                           withLog(task.progress), task.frames, task.frameDone, task.pilots);
      if (rank == 0) {
        printStats("this rank", r.stats);
        if (job.quality.estimate) {
          printAccuracy(r.accuracy, r.stats.renderSeconds);
          if (task.accuracy) task.accuracy(farm::accuracyTag(r.accuracy.total));
        }
      }
      return 0;
    }
    case farm::JobKind::Samples:
      return runSamplesJob(job, output, source, withLog(task.progress), task.accuracy,
                           {task.jobFirstTimestep, task.jobLastTimestep}, task.frameDone, task.pilots);
  }
  return 3;
}

}  // namespace

int runJobOrAbort(const farm::JobSpec& job, const std::string& output, const TaskOptions& task) {
  installTerminateHandler();
  const auto prepared = prepareJob(job, output, MPI_COMM_WORLD, task.volumes);
  if (!prepared) return kUserErrorExitCode;
  const std::shared_ptr<const farm::VolumeSource> source = *prepared;
  warnIfBoundToFewCores();
  return runRankGuarded([&]() -> int {
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    try {
      return runJobKind(job, output, source, task);
    } catch (const TargetUnreachable& e) {  // thrown on every rank alike, before any output
      if (rank == 0) std::fprintf(stderr, "farm-render: error: %s\n", e.what());
      return kUserErrorExitCode;
    }
  });
}

}  // namespace worker
