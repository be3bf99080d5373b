// Reads a video file back: what its streams are, how many video frames it
// really holds (by demuxing every packet, not from headers), the subtitle
// cues, and any decoded frame as RGB24. For tests, checks and tools.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace farm {

struct ImageRGB8;

struct ProbedSubtitle {
  double start = 0, end = 0;  // seconds
  std::string text;           // the packet's text as stored (SubRip: plain UTF-8, "\r\n" between lines)
};

struct ProbedStream {
  enum class Kind { Video, Audio, Subtitle, Other };
  Kind kind = Kind::Other;
  std::string codec;         // FFmpeg's codec name: "h264", "subrip", "ass", ...
  int width = 0, height = 0; // video
  std::string pixelFormat;   // video: FFmpeg's name, "yuv420p" (playable H.264), "gbrp" (lossless RGB segments)
  double fps = 0;            // video: average frame rate
  int64_t packets = 0;       // demuxed packets (video: the frame count)
  std::vector<ProbedSubtitle> subtitles;
};

struct VideoProbe {
  std::string container;     // demuxer name, e.g. "matroska,webm"
  double durationSeconds = 0;
  std::vector<std::pair<std::string, std::string>> tags;  // the container's, values with trailing blanks trimmed
  std::vector<ProbedStream> streams;

  int count(ProbedStream::Kind kind) const;
  const ProbedStream* first(ProbedStream::Kind kind) const;  // nullptr if none
};

// Throws std::runtime_error when the file cannot be opened or read.
VideoProbe probeVideo(const std::string& path);

// The container's tags alone (the header, no packets), trimmed like VideoProbe::tags.
std::vector<std::pair<std::string, std::string>> readVideoTags(const std::string& path);

// Decodes frame `index` (0-based, presentation order) of the first video
// stream into RGB24. False when the video has fewer frames; throws
// std::runtime_error on unreadable files.
bool decodeFrame(const std::string& path, int index, ImageRGB8& out);

}  // namespace farm
