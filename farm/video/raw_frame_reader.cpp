#include "farm/video/raw_frame_reader.h"

#include <stdexcept>

#include "farm/video/ffmpeg_handles.h"
#include "farm/video/video_encoder.h"

namespace farm {

struct RawFrameReader::State {
  std::string path;
  ffmpeg::Input input;
  ffmpeg::Packet packet = ffmpeg::Packet(av_packet_alloc());
  int stream = -1, width = 0, height = 0, frames = 0;
};

RawFrameReader::RawFrameReader(const std::string& path) : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.path = path;
  s.input = ffmpeg::openInput(path);
  s.stream = ffmpeg::check(av_find_best_stream(s.input.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0),
                           "no video stream in " + path);
  const AVCodecParameters& p = *s.input->streams[s.stream]->codecpar;
  if (p.codec_id != AV_CODEC_ID_RAWVIDEO || p.format != AV_PIX_FMT_YUV420P)
    throw std::runtime_error(path + ": not raw yuv420p video");
  s.width = p.width;
  s.height = p.height;
}

RawFrameReader::~RawFrameReader() = default;

int RawFrameReader::width() const { return state_->width; }
int RawFrameReader::height() const { return state_->height; }
int RawFrameReader::framesRead() const { return state_->frames; }

bool RawFrameReader::next(std::vector<uint8_t>& packed) {
  State& s = *state_;
  for (;;) {
    const int r = av_read_frame(s.input.get(), s.packet.get());
    if (r == AVERROR_EOF) return false;
    ffmpeg::check(r, "cannot read " + s.path);
    if (s.packet->stream_index != s.stream) {
      av_packet_unref(s.packet.get());
      continue;
    }
    const size_t expected = yuv420pBytes(s.width, s.height), size = size_t(s.packet->size);
    if (size != expected) {
      av_packet_unref(s.packet.get());
      throw std::runtime_error(s.path + ": frame " + std::to_string(s.frames) + " holds " + std::to_string(size) +
                               " bytes, a " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                               " yuv420p frame " + std::to_string(expected));
    }
    packed.assign(s.packet->data, s.packet->data + size);
    av_packet_unref(s.packet.get());
    ++s.frames;
    return true;
  }
}

}  // namespace farm
