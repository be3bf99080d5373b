// Reads the frames of a video's first video stream in presentation order, as
// RGB24, one after another (no seeking): what a final encode does with the
// lossless segments of a chunked video job, and what decodeFrame uses.
#pragma once

#include <memory>
#include <string>

namespace farm {

struct ImageRGB8;

class VideoFrameReader {
 public:
  // Throws std::runtime_error when the file cannot be opened or has no video.
  explicit VideoFrameReader(const std::string& path);
  ~VideoFrameReader();
  VideoFrameReader(const VideoFrameReader&) = delete;
  VideoFrameReader& operator=(const VideoFrameReader&) = delete;

  // The next frame; false at the end. Throws on a decoding error.
  bool next(ImageRGB8& out);
  int framesRead() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace farm
