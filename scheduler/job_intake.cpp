#include "scheduler/job_intake.h"

#include <filesystem>

#include "farm/animation/keyframe_timeline.h"
#include "farm/job/job_parser.h"

namespace scheduler {

namespace pb = volfarm::wire;

namespace {

void refuseIf(bool refuse, pb::Error::Code code, const std::string& message) {
  if (refuse) throw IntakeError(code, message);
}

// The name that stands for the XML in error messages: the client's file
// name, without folders (they mean nothing on this machine).
std::string displayName(const std::string& fileName) {
  const std::string base = std::filesystem::path(fileName).filename().string();
  return base.empty() ? "job.xml" : base;
}

}  // namespace

Intake acceptJob(const pb::SubmitRequest& request, const ServerConfig& config, int queuedByOwner) {
  refuseIf(queuedByOwner >= config.maxQueuedPerClient, pb::Error::LIMIT,
           "you have " + std::to_string(queuedByOwner) + " jobs queued or running, the limit is " +
               std::to_string(config.maxQueuedPerClient) + ": wait for some to finish or cancel some");
  refuseIf(request.job_xml().empty(), pb::Error::BAD_JOB, "the submit request holds no job XML");
  Intake in;
  const std::string name = displayName(request.file_name());
  try {
    farm::ParseOptions options;
    options.dataRoot = config.dataRoot;
    in.spec = farm::parseJobString(request.job_xml(), name, config.dataRoot, options);
  } catch (const farm::JobError& e) {
    throw IntakeError(pb::Error::BAD_JOB, e.what());
  } catch (const std::exception& e) {
    throw IntakeError(pb::Error::BAD_JOB, name + ": " + e.what());
  }
  const farm::JobSpec& j = in.spec;
  const auto pixels = [](int w, int h) { return int64_t(w) * h; };
  const int64_t maxPixels = config.maxPixels;
  switch (j.kind) {
    case farm::JobKind::Image:
      refuseIf(pixels(j.image.width, j.image.height) > maxPixels, pb::Error::TOO_LARGE,
               name + ": the image is " + std::to_string(j.image.width) + "x" + std::to_string(j.image.height) +
                   ", over this server's limit of " + std::to_string(maxPixels) + " pixels");
      break;
    case farm::JobKind::Video:
      refuseIf(pixels(j.video.width, j.video.height) > maxPixels, pb::Error::TOO_LARGE,
               name + ": the video is " + std::to_string(j.video.width) + "x" + std::to_string(j.video.height) +
                   ", over this server's limit of " + std::to_string(maxPixels) + " pixels a frame");
      break;
    case farm::JobKind::Samples:
      refuseIf(pixels(j.samples.width, j.samples.height) > maxPixels, pb::Error::TOO_LARGE,
               name + ": the views are over this server's limit of " + std::to_string(maxPixels) + " pixels");
      break;
  }
  if (j.kind == farm::JobKind::Video) {
    const int frames = farm::videoFrameCount(j.video);
    refuseIf(frames > config.maxFrames, pb::Error::TOO_LARGE,
             name + ": the video has " + std::to_string(frames) + " frames, over this server's limit of " +
                 std::to_string(config.maxFrames));
  }
  PlanSettings settings;
  settings.chunk = request.chunk_frames() > 0 ? request.chunk_frames() : config.chunkFrames;
  settings.ranks = request.ranks_per_task() > 0 ? std::min(request.ranks_per_task(), config.ranks) : config.ranksPerTask;
  settings.taskSeconds = config.taskSeconds;
  settings.samplesPerSecond = config.samplesPerSecond;
  try {
    in.plan = request.estimate() ? planEstimate(j, settings, request.estimate_json()) : planJob(j, settings);
  } catch (const std::exception& e) {
    throw IntakeError(pb::Error::BAD_JOB, name + ": " + e.what());
  }
  refuseIf(j.kind == farm::JobKind::Samples && in.plan.total > config.maxViews, pb::Error::TOO_LARGE,
           name + ": the job has " + std::to_string(in.plan.total) + " views (all time steps), over this server's limit of " +
               std::to_string(config.maxViews));
  return in;
}

}  // namespace scheduler
