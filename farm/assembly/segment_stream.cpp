#include "farm/assembly/segment_stream.h"

#include <stdexcept>

namespace farm {

namespace {
bool joins(const ProbedStream& v, VideoAssembly mode) {
  if (mode == VideoAssembly::Concat) return v.codec == "h264" && v.pixelFormat == "yuv420p";
  return isRawSegment(v) || (v.codec == "h264" && v.pixelFormat == "gbrp") ||
         (v.codec == "ffv1" && v.pixelFormat == "bgr0");
}
}  // namespace

bool isRawSegment(const ProbedStream& video) { return video.codec == "rawvideo" && video.pixelFormat == "yuv420p"; }

void checkSegmentStream(const std::string& segment, const ProbedStream* video, VideoAssembly mode) {
  if (video && joins(*video, mode)) return;
  const std::string holds = video ? video->codec + " " + video->pixelFormat : "no video stream";
  const std::string reads = mode == VideoAssembly::Encode ? "raw yuv420p or lossless RGB segments (rawvideo yuv420p, H.264 gbrp, or FFV1 bgr0 of older builds)"
                                                          : "yuv420p H.264 segments";
  throw std::runtime_error(segment + ": not a segment the " + std::string(toString(mode)) + " assembly reads (it holds " +
                           holds + "; the " + toString(mode) + " assembly reads " + reads + ")");
}

}  // namespace farm
