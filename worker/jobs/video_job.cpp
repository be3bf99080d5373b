#include "worker/jobs/video_job.h"

#include <mpi.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstring>
#include <deque>

#include "farm/animation/keyframe_path.h"
#include "farm/animation/subtitle_cues.h"
#include "farm/assembly/job_video.h"
#include "farm/overlay/job_overlays.h"
#include "farm/video/video_encoder.h"
#include "worker/groups/frame_renderer.h"
#include "worker/groups/job_groups.h"
#include "worker/groups/ordered_frames.h"
#include "worker/groups/render_groups.h"

namespace worker {

namespace {

constexpr int kFrameTag = 0x7710;  // a finished RGB frame, group root -> world rank 0
constexpr int kPilotFrames = 3;    // the accuracy pilot's views, spread over the video
// Every 8th frame of the whole video is checked, and a chunk's first frame (so
// that every chunk reports its error): a check is two or three renders at an eighth of the side, and
// checking all 200 frames of examples/taylor-green-tour.xml cost 17 % of the
// job's CPU time (3.55 -> 4.18 s, 50 frames, load 15); frames 1/25 s apart
// differ little in view and time.
constexpr int kCheckEvery = 8;

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Frames in flight from a group root to world rank 0.
struct PendingSend {
  std::vector<uint8_t> bytes;
  MPI_Request request;
};

}  // namespace

VideoJobResult runVideoJob(const farm::JobSpec& job, const std::string& output,
                           std::shared_ptr<const farm::VolumeSource> source, int groupSize,
                           const farm::ProgressCallback& progress, const FrameSpan& span) {
  std::vector<farm::FrameParams> frames = farm::interpolateFrames(job);
  const std::vector<farm::FrameParams> whole = frames;  // the pilot's and the checks' views: frames of the whole video
  const int all = int(frames.size());
  const int last = span.last < 0 ? all - 1 : span.last;
  if (span.first < 0 || span.first > last || last >= all)
    throw std::invalid_argument("frames " + std::to_string(span.first) + "-" + std::to_string(last) +
                                " are not in the video's 0-" + std::to_string(all - 1));
  const bool segment = span.first > 0 || last < all - 1;
  frames = std::vector<farm::FrameParams>(frames.begin() + span.first, frames.begin() + last + 1);
  const int total = int(frames.size());
  const int w = job.video.width, h = job.video.height;
  // Callers other than farm-render may leave the choice to us (job_groups.h).
  if (groupSize <= 0) groupSize = resolveGroupSize(job, *source, MPI_COMM_WORLD);
  RenderGroups groups(MPI_COMM_WORLD, groupSize);
  FrameRenderer renderer(groups.group(), job, source);
  if (job.dataset.prefetch) renderer.enablePrefetch(memoryBudgetPerRank(job, MPI_COMM_WORLD));
  const bool root = groups.worldRank() == 0;

  // The accuracy: group 0's pilot over frames of the whole video (every chunk
  // of a job sees the same ones), then each frame checked in its group.
  std::vector<FrameRequest> requests;
  for (const farm::FrameParams& f : whole) requests.push_back(FrameRequest{f.view, f.time, f.ranges, -1, w, h});
  GroupPilot checker(renderer, job, [&](int i) { return requests[size_t(i)]; }, all, false);
  const JobQuality quality =
      decideQuality(job, groups.groupIndex() == 0 ? &checker : nullptr, MPI_COMM_WORLD,
                    videoPilotFrames(requests, source->timesteps(), job.effects.timeBlend, kPilotFrames), all,
                    groups.groupCount());
  farm::AccuracyGuard guard(job.quality, quality.pilot);

  // World rank 0 encodes; it opens the file before the first frame.
  std::unique_ptr<farm::VideoEncoder> encoder;
  std::unique_ptr<OrderedFrames> ordered;
  std::unique_ptr<farm::ProgressMeter> meter;
  double encodeSeconds = 0;
  if (root) {
    encoder = std::make_unique<farm::VideoEncoder>();
    farm::openJobVideo(*encoder, job, output,
                       !segment        ? farm::VideoFileKind::Whole
                       : span.lossless ? farm::VideoFileKind::LosslessSegment
                                       : farm::VideoFileKind::Segment);
    meter = std::make_unique<farm::ProgressMeter>("video frames", total, progress);
    ordered = std::make_unique<OrderedFrames>([&](int, const farm::ImageRGB8& f) {
      const auto start = std::chrono::steady_clock::now();
      encoder->addFrame(f);
      encodeSeconds += seconds(start);
      meter->advance();
    });
  }
  const size_t frameBytes = size_t(w) * h * 3;
  // Rank 0 takes every frame that has arrived from other groups.
  auto drain = [&](bool block, int& received) {
    while (true) {
      int flag = 0;
      MPI_Status st;
      if (block) MPI_Probe(MPI_ANY_SOURCE, kFrameTag, MPI_COMM_WORLD, &st), flag = 1;
      else MPI_Iprobe(MPI_ANY_SOURCE, kFrameTag, MPI_COMM_WORLD, &flag, &st);
      if (!flag) return;
      farm::ImageRGB8 f{w, h, std::vector<uint8_t>(frameBytes + sizeof(int))};
      MPI_Recv(f.rgb.data(), int(f.rgb.size()), MPI_BYTE, st.MPI_SOURCE, kFrameTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      int index = 0;
      std::memcpy(&index, f.rgb.data() + frameBytes, sizeof(int));
      f.rgb.resize(frameBytes);
      ordered->add(index, std::move(f));
      ++received;
      if (block) return;
    }
  };

  int receivedFromOthers = 0;
  std::deque<PendingSend> sends;
  std::unique_ptr<farm::JobOverlays> overlays;  // on group roots, which finish frames
  uint64_t overlayPixels = 0;
  const FrameQueueResult done = runFrameQueue(groups, total, [&](const FrameContext& ctx) {
    const farm::FrameParams& fp = frames[size_t(ctx.frame)];
    if (root) drain(false, receivedFromOthers);
    const int index = span.first + ctx.frame;  // in the whole video
    if (job.quality.estimate && (index % kCheckEvery == 0 || ctx.frame == 0)) guard.check(checker, index);
    farm::PartialImage& img = renderer.renderInPlace(checker.request(index, guard.setting()));  // painted and converted before the next frame
    if (ctx.poll) ctx.poll();
    if (!groups.isGroupRoot()) return;
    if (!overlays) overlays = std::make_unique<farm::JobOverlays>(job, source->info());
    overlayPixels += overlays->paint(img, fp.time, span.first + ctx.frame, fp.ranges);  // the frame of the whole video
    farm::ImageRGB8 rgb = farm::toRGB8(img, job.video.background);
    if (root) {
      ordered->add(ctx.frame, std::move(rgb));
      drain(false, receivedFromOthers);
      return;
    }
    PendingSend& s = sends.emplace_back();
    s.bytes = std::move(rgb.rgb);
    s.bytes.resize(frameBytes + sizeof(int));
    std::memcpy(s.bytes.data() + frameBytes, &ctx.frame, sizeof(int));
    MPI_Isend(s.bytes.data(), int(s.bytes.size()), MPI_BYTE, 0, kFrameTag, MPI_COMM_WORLD, &s.request);
    // Free the buffers of frames rank 0 has taken.
    while (!sends.empty()) {
      int flag = 0;
      MPI_Test(&sends.front().request, &flag, MPI_STATUS_IGNORE);
      if (!flag) break;
      sends.pop_front();
    }
  });
  for (PendingSend& s : sends) MPI_Wait(&s.request, MPI_STATUS_IGNORE);

  VideoJobResult result;
  if (root) {
    const int fromOthers = total - int(done.myFrames.size());
    while (receivedFromOthers < fromOthers) drain(true, receivedFromOthers);
  }
  result.accuracy = gatherAccuracy(reportOf(guard, quality), groups.isGroupRoot(), MPI_COMM_WORLD);
  if (root) {
    if (job.quality.estimate) encoder->setReservedTag(farm::kAccuracyTag, farm::accuracyTag(result.accuracy.total));
    const auto start = std::chrono::steady_clock::now();
    encoder->finish();
    encodeSeconds += seconds(start);
    if (segment)
      spdlog::info("wrote {}: frames {}-{} of {}, {}x{} at {} fps", output, span.first, last, all, w, h, job.video.fps);
    else
      spdlog::info("wrote {}: {} frames {}x{} at {} fps", output, ordered->written(), w, h, job.video.fps);
    if (groups.groupCount() > 1)
      for (int g = 0; g < groups.groupCount(); ++g)
        spdlog::info("group {} rendered {} frames", g, done.framesByGroup[size_t(g)].size());
  }
  result.frames = total;
  result.stats = renderer.stats();
  result.stats.overlayPixels += overlayPixels;
  result.stats.encodeSeconds += encodeSeconds;
  return result;
}

}  // namespace worker
