// H.264 (libx264, yuv420p) in Matroska with an optional SubRip subtitle
// track, through the FFmpeg C API; or, for segments, lossless RGB H.264
// (libx264rgb, qp 0) or the H.264 encoder's own input uncompressed (raw yuv420p).
//
// Atomic output: everything is written to a hidden temporary file next to the
// output (".NAME.partial-PID.mkv" in the same folder, so the rename stays on
// one file system) and renamed onto the output name by finish(). An encoder
// destroyed without finish() (an exception midway) deletes the temporary file:
// no half-written video ever stands under the output name.
//
// Odd sizes are refused (yuv420p halves both axes); the job parser refuses
// them too, so a job never gets this far with one.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace farm {

struct ImageRGB8;

struct VideoEncoderOptions {
  std::string preset = "veryfast";  // libx264 preset: speed against size at the same quality
  bool subtitles = true;            // add a subtitle stream (false: addSubtitle() throws)
  int threads = 0;                  // libx264 threads, 0 = its own choice
  // The exact RGB pixels (libx264rgb at qp 0) instead of yuv420p (no bit rate, no preset):
  // a video segment that a final encode reads back unchanged (video_reader.h).
  bool lossless = false;
  // The frames as the H.264 encoder takes them, uncompressed: yuv420p after the
  // same RGB conversion (rawvideo in Matroska, fourcc I420; no bit rate, no
  // preset). A final encode feeds them to x264 as they are (addYuv420), so it
  // neither decodes nor converts, and writes what one encoder fed the RGB
  // frames writes. 1.5 bytes a pixel: the scheduler bounds their disk use.
  bool raw = false;
  // Remuxing instead of encoding: the video stream takes its codec parameters
  // from this H.264 segment (written by an encoder with the same settings),
  // and appendEncoded() copies segments' packets without re-encoding.
  std::string copyCodecFrom;
  // Container tags (Matroska's global tags; ffprobe lists them under
  // format): written with the header.
  std::vector<std::pair<std::string, std::string>> metadata;
  // Tags whose values are known only when the file is finished (a job's
  // estimated error): the header reserves kReservedTagBytes for each, and
  // setReservedTag() fills them before finish(). (The file is then written
  // without Matroska's optional CRC-32 elements, which the fill would break.)
  std::vector<std::string> reservedTags;
  // The container is written at finish(), not at open: the encoded packets
  // wait in a spool file beside the temporary one, so that tags given by
  // addTag() until then go into the header. The file is the one a direct
  // write with those tags in `metadata` makes, byte for byte (the muxer sees
  // the same calls): an assembly that encodes segments as they come, whose
  // header names every segment's estimate.
  bool writeAtFinish = false;
};

constexpr size_t kReservedTagBytes = 400;

class VideoEncoder {
 public:
  VideoEncoder();
  ~VideoEncoder();  // without finish(): discards the temporary file
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  // fps may be fractional (29.97 is stored as the rational 2997/100).
  // Throws std::invalid_argument for odd or non-positive sizes, fps <= 0 or
  // bitrate <= 0, std::runtime_error when FFmpeg fails (message included).
  void open(const std::string& path, int width, int height, double fps, int64_t bitrateBitsPerSecond,
            const VideoEncoderOptions& options = {});

  // The next frame in presentation order: width x height RGB24 pixels, top row
  // first, `strideBytes` apart (0: tightly packed, 3 * width).
  void addFrame(const uint8_t* rgb24, int strideBytes = 0);
  void addFrame(const ImageRGB8& frame);  // must be width x height

  // The next frame as yuv420p, packed (the Y rows, then the U and the V rows,
  // no padding: yuv420pBytes(width, height) bytes), as a raw segment holds it:
  // what addFrame would have made of its RGB frame. H.264 and raw encoders only.
  void addYuv420(const uint8_t* packed, size_t bytes);

  // Copy mode (options.copyCodecFrom): the packets of `segmentPath`, a video
  // of the same codec parameters, follow the frames so far, retimed as if one
  // encoder had written them all. Throws std::invalid_argument for a segment
  // of other parameters.
  void appendEncoded(const std::string& segmentPath);

  // A cue shown from startSeconds to endSeconds (UTF-8, '\n' for new lines).
  // Any time before finish(); cues given before the frames they cover
  // interleave best (e.g. all of them right after open()).
  void addSubtitle(double startSeconds, double endSeconds, const std::string& utf8Text);

  // A container tag after `metadata`'s (options.writeAtFinish only; before finish()).
  void addTag(const std::string& key, const std::string& value);

  // The value of a tag reserved at open (at most kReservedTagBytes; padded
  // with NUL bytes, where Matroska's strings may end). Throws
  // std::invalid_argument otherwise.
  void setReservedTag(const std::string& key, const std::string& value);

  // Flushes the encoder, writes the trailer, fills the reserved tags and
  // renames the file into place.
  void finish();

  bool isOpen() const;
  int64_t framesAdded() const;
  const std::string& temporaryPath() const;  // "" when not open

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Bytes of one packed yuv420p frame (width and height even).
constexpr size_t yuv420pBytes(int width, int height) { return size_t(width) * size_t(height) * 3 / 2; }

// The hidden temporary name used for `outputPath` by this process.
std::string partialVideoPath(const std::string& outputPath);

}  // namespace farm
