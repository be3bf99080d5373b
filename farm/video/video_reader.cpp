#include "farm/video/video_reader.h"

#include <stdexcept>

#include "farm/image/image.h"
#include "farm/video/ffmpeg_handles.h"

namespace farm {

struct VideoFrameReader::State {
  std::string path;
  ffmpeg::Input input;
  ffmpeg::CodecContext decoder;
  ffmpeg::Packet packet = ffmpeg::Packet(av_packet_alloc());
  ffmpeg::Frame frame = ffmpeg::Frame(av_frame_alloc());
  ffmpeg::Scale toRgb;
  int stream = -1;
  int frames = 0;
  bool flushed = false;

  // Converts to RGB24: a lossless repack for RGB sources (lossless segments, gbrp),
  // BT.601 bicubic for yuv420p.
  void convert(ImageRGB8& out) {
    const AVFrame& f = *frame;
    if (!toRgb)
      toRgb.reset(sws_getContext(f.width, f.height, AVPixelFormat(f.format), f.width, f.height, AV_PIX_FMT_RGB24,
                                 SWS_BICUBIC, nullptr, nullptr, nullptr));
    if (!toRgb) throw std::runtime_error("cannot convert a decoded frame of " + path + " to RGB");
    out.width = f.width;
    out.height = f.height;
    out.rgb.assign(size_t(f.width) * f.height * 3, 0);
    uint8_t* planes[] = {out.rgb.data()};
    const int strides[] = {3 * f.width};
    sws_scale(toRgb.get(), f.data, f.linesize, 0, f.height, planes, strides);
  }

  // A frame from the decoder, if it has one ready.
  bool receive(ImageRGB8& out) {
    const int r = avcodec_receive_frame(decoder.get(), frame.get());
    if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return false;
    ffmpeg::check(r, "cannot decode " + path);
    convert(out);
    av_frame_unref(frame.get());
    ++frames;
    return true;
  }
};

VideoFrameReader::VideoFrameReader(const std::string& path) : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.path = path;
  s.input = ffmpeg::openInput(path);
  const AVCodec* codec = nullptr;
  s.stream = ffmpeg::check(av_find_best_stream(s.input.get(), AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0),
                           "no video stream in " + path);
  s.decoder.reset(avcodec_alloc_context3(codec));
  ffmpeg::check(avcodec_parameters_to_context(s.decoder.get(), s.input->streams[s.stream]->codecpar),
                "cannot set up the decoder for " + path);
  ffmpeg::check(avcodec_open2(s.decoder.get(), codec, nullptr), "cannot open the decoder for " + path);
}

VideoFrameReader::~VideoFrameReader() = default;

int VideoFrameReader::framesRead() const { return state_->frames; }

bool VideoFrameReader::next(ImageRGB8& out) {
  State& s = *state_;
  for (;;) {
    if (s.receive(out)) return true;
    if (s.flushed) return false;
    const int r = av_read_frame(s.input.get(), s.packet.get());
    if (r == AVERROR_EOF) {
      ffmpeg::check(avcodec_send_packet(s.decoder.get(), nullptr), "cannot flush the decoder of " + s.path);
      s.flushed = true;
      continue;
    }
    ffmpeg::check(r, "cannot read " + s.path);
    if (s.packet->stream_index == s.stream)
      ffmpeg::check(avcodec_send_packet(s.decoder.get(), s.packet.get()), "cannot decode " + s.path);
    av_packet_unref(s.packet.get());
  }
}

}  // namespace farm
