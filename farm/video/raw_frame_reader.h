// Reads the frames of a raw yuv420p video (a raw segment of a chunked video
// job: rawvideo in Matroska, video_encoder.h's `raw`) as the packed bytes they
// are stored as, one after another, without decoding or converting: what a
// final encode hands to x264 (VideoEncoder::addYuv420).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace farm {

class RawFrameReader {
 public:
  // Throws std::runtime_error naming `path` when it cannot be opened or its
  // first video stream is not raw yuv420p.
  explicit RawFrameReader(const std::string& path);
  ~RawFrameReader();
  RawFrameReader(const RawFrameReader&) = delete;
  RawFrameReader& operator=(const RawFrameReader&) = delete;

  int width() const;
  int height() const;
  // The next frame's packed yuv420p bytes; false at the end. Throws naming the
  // file and the frame when a frame is not yuv420pBytes(width, height) long.
  bool next(std::vector<uint8_t>& packed);
  int framesRead() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace farm
