#include "worker/jobs/video_job.h"

#include <mpi.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "farm/animation/keyframe_path.h"
#include "farm/assembly/job_video.h"
#include "farm/overlay/job_overlays.h"
#include "farm/video/video_encoder.h"
#include "worker/groups/frame_mail.h"
#include "worker/groups/frame_stripes.h"
#include "worker/groups/frame_renderer.h"
#include "worker/groups/job_groups.h"
#include "worker/groups/ordered_frames.h"
#include "worker/groups/render_groups.h"

namespace worker {

namespace {

constexpr int kPilotFrames = 3;    // the accuracy pilot's views with a target, spread over the video
// Every 8th frame of the whole video is checked, and a chunk's first frame (so
// that every chunk reports its error): a check is two or three renders at an eighth of the side, and
// checking all 200 frames of examples/taylor-green-tour.xml cost 17 % of its
// job's CPU time (3.55 -> 4.18 s, 50 frames, load 15); frames 1/25 s apart
// differ little in view and time.
constexpr int kCheckEvery = 8;

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// The frames of a span, each interpolated as in the whole video.
struct SpanFrames {
  std::vector<farm::FrameParams> whole;   // the pilot's and the checks' views: frames of the whole video
  std::vector<farm::FrameParams> frames;  // the span's
  int all = 0;            // frames of the whole video
  int first = 0, last = 0;  // of the whole video, inclusive
  bool segment() const { return first > 0 || last < all - 1; }
};

SpanFrames framesOf(const farm::JobSpec& job, const FrameSpan& span) {
  SpanFrames s;
  s.whole = farm::interpolateFrames(job);
  s.all = int(s.whole.size());
  s.first = span.first;
  s.last = span.last < 0 ? s.all - 1 : span.last;
  if (s.first < 0 || s.first > s.last || s.last >= s.all)
    throw std::invalid_argument("frames " + std::to_string(s.first) + "-" + std::to_string(s.last) +
                                " are not in the video's 0-" + std::to_string(s.all - 1));
  s.frames.assign(s.whole.begin() + s.first, s.whole.begin() + s.last + 1);
  return s;
}

// World rank 0's end of the job: the file, opened before the first frame;
// frames from any group, in any order, encoded in order.
class VideoSink {
 public:
  VideoSink(const farm::JobSpec& job, const std::string& output, farm::VideoFileKind kind, int frames,
            const farm::ProgressCallback& progress, int firstFrame, FrameDoneCallback frameDone)
      : meter_("video frames", frames, progress),
        ordered_([this](int i, const farm::ImageRGB8& f) { encode(i, f); }),
        frames_(frames),
        firstFrame_(firstFrame),
        frameDone_(std::move(frameDone)),
        inbox_(MPI_COMM_WORLD, job.video.width, job.video.height, frames) {
    farm::openJobVideo(encoder_, job, output, kind);
  }
  void add(int frame, farm::ImageRGB8 rgb) { ordered_.add(frame, std::move(rgb)); }
  void takeArrived() {
    while (std::optional<MailedFrame> f = inbox_.poll()) add(f->index, std::move(f->rgb));
  }
  // Waits for the frames other groups render.
  void takeRest(int fromOthers) {
    while (inbox_.received() < fromOthers) {
      MailedFrame f = inbox_.wait();
      add(f.index, std::move(f.rgb));
    }
  }
  // Closes the file, with the job's estimated accuracy in its tags when it has one.
  void close(const farm::JobSpec& job, const AccuracyReport& accuracy) {
    if (job.quality.estimate) encoder_.setReservedTag(farm::kAccuracyTag, farm::accuracyTag(accuracy.total));
    const auto start = std::chrono::steady_clock::now();
    encoder_.finish();
    encodeSeconds_ += seconds(start);
  }
  int written() const { return ordered_.written(); }
  double encodeSeconds() const { return encodeSeconds_; }

 private:
  void encode(int i, const farm::ImageRGB8& f) {
    const auto start = std::chrono::steady_clock::now();
    encoder_.addFrame(f);
    encodeSeconds_ += seconds(start);
    meter_.advance();  // first: the progress goes out before the preview is made
    // The frame exists already: hand it over and let the throttle drop it (due()
    // is for frames made only for the preview).
    if (frameDone_) frameDone_(firstFrame_ + i, f, i == frames_ - 1);
  }
  farm::VideoEncoder encoder_;
  farm::ProgressMeter meter_;
  OrderedFrames ordered_;
  int frames_, firstFrame_;
  FrameDoneCallback frameDone_;
  FrameInbox inbox_;
  double encodeSeconds_ = 0;
};

// Rank 0's setting on every rank of `comm`.
farm::QualitySetting broadcastSetting(const farm::QualitySetting& s, MPI_Comm comm) {
  float knobs[3] = {float(s.classification == farm::Classification::PreIntegrated), s.step, s.termination};
  MPI_Bcast(knobs, 3, MPI_FLOAT, 0, comm);
  return {knobs[0] != 0 ? farm::Classification::PreIntegrated : farm::Classification::Point, knobs[1], knobs[2]};
}

farm::VideoFileKind fileKind(const SpanFrames& s, const FrameSpan& span) {
  if (!s.segment()) return farm::VideoFileKind::Whole;
  return span.segment;
}

void logWritten(const farm::JobSpec& job, const std::string& output, const SpanFrames& s, const VideoSink& sink,
                const RenderGroups& groups, const FrameQueueResult& done, int stripedOver) {
  const int w = job.video.width, h = job.video.height;
  if (s.segment())
    spdlog::info("wrote {}: frames {}-{} of {}, {}x{} at {} fps", output, s.first, s.last, s.all, w, h, job.video.fps);
  else
    spdlog::info("wrote {}: {} frames {}x{} at {} fps", output, sink.written(), w, h, job.video.fps);
  if (stripedOver > 1) spdlog::info("frame {} rendered in stripes by all {} ranks", s.first, stripedOver);
  if (groups.groupCount() > 1)
    for (int g = 0; g < groups.groupCount(); ++g)
      spdlog::info("group {} rendered {} frames", g, done.framesByGroup[size_t(g)].size());
}

}  // namespace

VideoJobResult runVideoJob(const farm::JobSpec& job, const std::string& output,
                           std::shared_ptr<const farm::VolumeSource> source, int groupSize,
                           const farm::ProgressCallback& progress, const FrameSpan& span,
                           const FrameDoneCallback& frameDone, const PilotKeeping& keeping) {
  const double cpuStart = farm::processCpuSeconds();
  const SpanFrames s = framesOf(job, span);
  const int total = int(s.frames.size());
  // Callers other than farm-render may leave the choice to us (job_groups.h).
  if (groupSize <= 0) groupSize = resolveGroupSize(job, *source, MPI_COMM_WORLD);
  RenderGroups groups(MPI_COMM_WORLD, groupSize);
  FrameRenderer renderer(groups.group(), job, source);
  if (job.dataset.prefetch) renderer.enablePrefetch(memoryBudgetPerRank(job, MPI_COMM_WORLD));
  // The video's first frame in stripes over every rank where every group is one
  // rank (frame_stripes.h; docs/compositing.md, "Render groups"): it is
  // finished about R times sooner, and is the one-rank frame bit for bit, so
  // the video is the same at any rank count. Groups of more ranks render it in
  // one group, as every other frame. A later chunk's first frame is nobody's
  // wait: striping it would only hold the other ranks while rank 0 finishes
  // it and checks it, so it goes through the queue like the rest.
  int worldRanks = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &worldRanks);
  const bool striped = total > 0 && s.first == 0 && worldRanks > 1 && groups.groupCount() == worldRanks;
  const int queued = striped ? 1 : 0;  // frames of the span rendered before the queue
  // A target chooses the first frame's setting: its pilot comes first. Without
  // one the pilot only estimates, and follows a striped first frame.
  const bool pilotFirst = !striped || bool(job.quality.targetPsnr);

  // The accuracy: group 0's pilot over frames of the whole video (every chunk
  // of a job sees the same ones), then each frame checked in its group.
  const int w = job.video.width, h = job.video.height;
  std::vector<FrameRequest> requests;
  for (const farm::FrameParams& f : s.whole) requests.push_back(FrameRequest{f.view, f.time, f.ranges, -1, w, h});
  GroupPilot checker(renderer, job, [&](int i) { return requests[size_t(i)]; }, s.all, false);
  std::optional<JobQuality> quality;
  std::optional<farm::AccuracyGuard> guard;
  const auto decide = [&] {
    quality = decideQuality(job, groups.groupIndex() == 0 ? &checker : nullptr, MPI_COMM_WORLD,
                            videoPilotFrames(requests, source->timesteps(), job.effects.timeBlend,
                                             pilotViewCount(job, kPilotFrames)),
                            s.all, groups.groupCount(), keeping);
    guard.emplace(job.quality, quality->pilot);
  };
  if (pilotFirst) decide();

  std::unique_ptr<VideoSink> sink;  // on world rank 0
  if (groups.worldRank() == 0) sink = std::make_unique<VideoSink>(job, output, fileKind(s, span), total, progress, s.first, frameDone);
  FrameOutbox outbox(MPI_COMM_WORLD, 0);  // on the other group roots
  std::unique_ptr<farm::JobOverlays> overlays;  // on group roots, which finish frames
  uint64_t overlayPixels = 0;
  // A finished frame (`at` in the span) on a group root: overlays, then to the file.
  const auto finish = [&](farm::PartialImage& img, int at) {
    const farm::FrameParams& fp = s.frames[size_t(at)];
    if (!overlays) overlays = std::make_unique<farm::JobOverlays>(job, source->info());
    overlayPixels += overlays->paint(img, fp.time, s.first + at, fp.ranges);
    farm::ImageRGB8 rgb = farm::toRGB8(img, job.video.background);
    if (sink) {
      sink->add(at, std::move(rgb));
      sink->takeArrived();
    } else {
      outbox.send(at, std::move(rgb));
    }
  };
  const auto checkFrame = [&](int index) {
    const farm::OutputAccuracy a = guard->check(checker, index);
    if (groups.isGroupRoot())
      spdlog::debug("frame {}: estimated psnr {:.2f} dB, p99.9 {:g} levels ({})", index, a.psnr, a.p999,
                    farm::settingText(a.setting));
  };

  if (striped) {
    // Group 0 checks it, as a group that takes a first frame does; with a
    // target before it (the check may go finer), and every rank renders it
    // with group 0's setting.
    farm::QualitySetting setting = farm::settingOf(job.quality);
    if (guard) {
      if (job.quality.estimate && groups.groupIndex() == 0) checkFrame(s.first);
      setting = broadcastSetting(guard->setting(), MPI_COMM_WORLD);
    }
    FrameRequest first = checker.request(s.first, setting);
    first.only = stripesOf(groups.worldRank(), worldRanks, w, h);
    if (first.only.empty()) first.only.push_back({});  // no stripe of its own (a frame of few rows): march nothing
    farm::PartialImage frame = gatherStripes(MPI_COMM_WORLD, renderer.renderInPlace(first));
    if (sink) finish(frame, 0);
    if (!guard) {
      decide();
      if (!(guard->setting() == setting))
        throw std::logic_error("the pilot of a job without a target chose another setting than the job's own");
      if (job.quality.estimate && groups.groupIndex() == 0) checkFrame(s.first);
    }
  }

  const FrameQueueResult done = runFrameQueue(groups, total - queued, [&](const FrameContext& ctx) {
    const int at = queued + ctx.frame;  // in the span
    const int index = s.first + at;     // in the whole video
    if (sink) sink->takeArrived();
    if (job.quality.estimate && (index % kCheckEvery == 0 || at == 0)) checkFrame(index);
    // Painted and converted before the next frame.
    farm::PartialImage& img = renderer.renderInPlace(checker.request(index, guard->setting()));
    if (ctx.poll) ctx.poll();
    if (!groups.isGroupRoot()) return;
    finish(img, at);
  });
  outbox.finish();

  VideoJobResult result;
  result.frames = total;
  result.stats = renderer.stats();
  result.stats.overlayPixels += overlayPixels;
  const int mine = int(done.myFrames.size()) + (groups.worldRank() == 0 ? queued : 0);
  if (sink) sink->takeRest(total - mine);
  result.accuracy = gatherAccuracy(
      reportOf(*guard, *quality, checker, farm::processCpuSeconds() - cpuStart, renderer.stats().samples),
      groups.isGroupRoot(), MPI_COMM_WORLD);
  if (sink) {
    sink->close(job, result.accuracy);
    logWritten(job, output, s, *sink, groups, done, striped ? worldRanks : 0);
    result.stats.encodeSeconds += sink->encodeSeconds();
  }
  return result;
}

}  // namespace worker
