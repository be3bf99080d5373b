#include "farm/assembly/video_assembly.h"

#include <chrono>
#include <stdexcept>

#include "farm/accuracy/estimate_report.h"
#include "farm/animation/keyframe_timeline.h"
#include "farm/assembly/job_video.h"
#include "farm/assembly/segment_stream.h"
#include "farm/image/image.h"
#include "farm/video/raw_frame_reader.h"
#include "farm/video/video_probe.h"
#include "farm/video/video_reader.h"

namespace farm {

const char* toString(VideoAssembly a) { return a == VideoAssembly::Encode ? "encode" : "concat"; }

VideoAssembly parseVideoAssembly(const std::string& name) {
  if (name == "encode") return VideoAssembly::Encode;
  if (name == "concat") return VideoAssembly::Concat;
  throw std::invalid_argument("video assembly '" + name + "': expected encode or concat");
}

namespace {

struct SegmentStream {
  int64_t frames = 0;
  bool raw = false;  // raw yuv420p, else lossless RGB (Encode) or H.264 (Concat)
};

// A segment's video stream, checked to be what `mode` joins: its frame count and form.
SegmentStream segmentStream(const std::string& segment, const JobSpec& job, VideoAssembly mode, OutputAccuracy& accuracy,
                            std::string& chunks, int firstFrame) {
  const VideoProbe p = probeVideo(segment);
  const ProbedStream* v = p.first(ProbedStream::Kind::Video);
  checkSegmentStream(segment, v, mode);
  if (v->width != job.video.width || v->height != job.video.height)
    throw std::runtime_error(segment + ": its frames are " + std::to_string(v->width) + "x" + std::to_string(v->height) +
                             ", the job's " + std::to_string(job.video.width) + "x" + std::to_string(job.video.height));
  for (const auto& [key, value] : p.tags)
    if (key == kAccuracyTag)
      if (const std::optional<OutputAccuracy> a = parseAccuracyTag(value)) {
        accuracy.merge(*a);
        chunks += (chunks.empty() ? "" : " | ") + std::to_string(firstFrame) + "-" +
                  std::to_string(firstFrame + int(v->packets) - 1) + ": " + value;
      }
  return {v->packets, isRawSegment(*v)};
}

// The frames of an Encode segment into `encoder`, as the encoder's own input:
// a raw segment's as they are stored, a lossless one's decoded to RGB.
// Gives each frame of `reader` to `add`, naming the segment in the encoder's complaint.
template <class Reader, class Frame, class Add>
void addFrames(Reader&& reader, Frame& frame, const std::string& segment, ProgressMeter& meter, Add add) {
  while (reader.next(frame)) {
    try {
      add(frame);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(segment + ": " + e.what());
    }
    meter.advance();
  }
}

void encodeSegment(VideoEncoder& encoder, const std::string& segment, bool raw, ProgressMeter& meter) {
  if (raw) {
    std::vector<uint8_t> frame;
    addFrames(RawFrameReader(segment), frame, segment, meter,
              [&](const std::vector<uint8_t>& f) { encoder.addYuv420(f.data(), f.size()); });
  } else {
    ImageRGB8 frame;
    addFrames(VideoFrameReader(segment), frame, segment, meter, [&](const ImageRGB8& f) { encoder.addFrame(f); });
  }
}

std::runtime_error frameCountError(int frames, int expected) {
  return std::runtime_error("the segments hold " + std::to_string(frames) + " frames, the job " +
                            std::to_string(expected));
}

}  // namespace

VideoAssemblyResult assembleVideo(const JobSpec& job, const std::vector<std::string>& segments,
                                  const std::string& output, VideoAssembly mode, const ProgressCallback& progress,
                                  const SegmentWait& waitFor) {
  const auto start = std::chrono::steady_clock::now();
  if (segments.empty()) throw std::runtime_error("no segments to assemble");
  const int expected = videoFrameCount(job.video);
  const auto wait = [&](size_t i) {
    if (waitFor) waitFor(i, segments[i]);
  };
  int frames = 0;
  OutputAccuracy accuracy;  // every segment's estimated error: the worst, and each one's
  std::string chunks;
  VideoEncoder encoder;
  VideoEncoderOptions options;
  ProgressMeter meter(std::string("assemble (") + toString(mode) + ")", expected, progress);
  if (mode == VideoAssembly::Concat) {
    // Every segment first: the header takes its codec parameters from the first, its tags from all.
    for (size_t i = 0; i < segments.size(); ++i) {
      wait(i);
      frames += int(segmentStream(segments[i], job, mode, accuracy, chunks, frames).frames);
    }
    if (frames != expected) throw frameCountError(frames, expected);
    options.copyCodecFrom = segments.front();
    if (!chunks.empty()) options.metadata.push_back({kAccuracyChunksTag, chunks});
    openJobVideo(encoder, job, output, VideoFileKind::Whole, options);
    for (const std::string& s : segments) {
      const int64_t before = encoder.framesAdded();
      encoder.appendEncoded(s);
      meter.advance(int(encoder.framesAdded() - before));
    }
  } else {
    // Each segment as it comes; the file (header with every segment's tag, then the packets) at the end.
    options.writeAtFinish = true;
    openJobVideo(encoder, job, output, VideoFileKind::Whole, options);
    for (size_t i = 0; i < segments.size(); ++i) {
      wait(i);
      const SegmentStream s = segmentStream(segments[i], job, mode, accuracy, chunks, frames);
      frames += int(s.frames);
      if (frames > expected) throw frameCountError(frames, expected);
      encodeSegment(encoder, segments[i], s.raw, meter);
    }
    if (frames != expected) throw frameCountError(frames, expected);
    if (!chunks.empty()) encoder.addTag(kAccuracyChunksTag, chunks);
  }
  if (encoder.framesAdded() != expected)
    throw std::runtime_error("assembled " + std::to_string(encoder.framesAdded()) + " frames, the job has " +
                             std::to_string(expected));
  if (job.quality.estimate) encoder.setReservedTag(kAccuracyTag, accuracy.outputs > 0 ? accuracyTag(accuracy) : "none");
  encoder.finish();
  return {expected, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()};
}

}  // namespace farm
