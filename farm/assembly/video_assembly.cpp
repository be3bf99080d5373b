#include "farm/assembly/video_assembly.h"

#include <chrono>
#include <stdexcept>

#include "farm/accuracy/estimate_report.h"
#include "farm/animation/keyframe_timeline.h"
#include "farm/assembly/job_video.h"
#include "farm/assembly/segment_stream.h"
#include "farm/image/image.h"
#include "farm/video/video_probe.h"
#include "farm/video/video_reader.h"

namespace farm {

const char* toString(VideoAssembly a) { return a == VideoAssembly::Encode ? "encode" : "concat"; }

VideoAssembly parseVideoAssembly(const std::string& name) {
  if (name == "encode") return VideoAssembly::Encode;
  if (name == "concat") return VideoAssembly::Concat;
  throw std::invalid_argument("video assembly '" + name + "': expected encode or concat");
}

VideoAssemblyResult assembleVideo(const JobSpec& job, const std::vector<std::string>& segments,
                                  const std::string& output, VideoAssembly mode, const ProgressCallback& progress) {
  const auto start = std::chrono::steady_clock::now();
  if (segments.empty()) throw std::runtime_error("no segments to assemble");
  const int expected = videoFrameCount(job.video);
  int frames = 0;
  OutputAccuracy accuracy;  // every segment's estimated error: the worst, and each one's
  std::string chunks;
  for (const std::string& s : segments) {
    const VideoProbe p = probeVideo(s);
    const ProbedStream* v = p.first(ProbedStream::Kind::Video);
    checkSegmentStream(s, v, mode);
    for (const auto& [key, value] : p.tags)
      if (key == kAccuracyTag)
        if (const std::optional<OutputAccuracy> a = parseAccuracyTag(value)) {
          accuracy.merge(*a);
          chunks += (chunks.empty() ? "" : " | ") + std::to_string(frames) + "-" +
                    std::to_string(frames + int(v->packets) - 1) + ": " + value;
        }
    frames += int(v->packets);
  }
  if (frames != expected)
    throw std::runtime_error("the segments hold " + std::to_string(frames) + " frames, the job " +
                             std::to_string(expected));

  VideoEncoder encoder;
  VideoEncoderOptions options;
  if (mode == VideoAssembly::Concat) options.copyCodecFrom = segments.front();
  if (!chunks.empty()) options.metadata.push_back({kAccuracyChunksTag, chunks});
  openJobVideo(encoder, job, output, VideoFileKind::Whole, options);
  ProgressMeter meter(std::string("assemble (") + toString(mode) + ")", expected, progress);
  ImageRGB8 frame;
  for (const std::string& s : segments) {
    if (mode == VideoAssembly::Concat) {
      const int64_t before = encoder.framesAdded();
      encoder.appendEncoded(s);
      meter.advance(int(encoder.framesAdded() - before));
      continue;
    }
    VideoFrameReader reader(s);
    while (reader.next(frame)) {
      encoder.addFrame(frame);
      meter.advance();
    }
  }
  if (encoder.framesAdded() != expected)
    throw std::runtime_error("assembled " + std::to_string(encoder.framesAdded()) + " frames, the job has " +
                             std::to_string(expected));
  if (job.quality.estimate) encoder.setReservedTag(kAccuracyTag, accuracy.outputs > 0 ? accuracyTag(accuracy) : "none");
  encoder.finish();
  return {expected, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()};
}

}  // namespace farm
