#include "farm/video/video_probe.h"

#include <stdexcept>

#include "farm/image/image.h"
#include "farm/video/ffmpeg_handles.h"

namespace farm {

namespace {

ProbedStream::Kind kindOf(AVMediaType type) {
  switch (type) {
    case AVMEDIA_TYPE_VIDEO: return ProbedStream::Kind::Video;
    case AVMEDIA_TYPE_AUDIO: return ProbedStream::Kind::Audio;
    case AVMEDIA_TYPE_SUBTITLE: return ProbedStream::Kind::Subtitle;
    default: return ProbedStream::Kind::Other;
  }
}

void toRGB(const AVFrame& frame, ImageRGB8& out) {
  ffmpeg::Scale scale(sws_getContext(frame.width, frame.height, AVPixelFormat(frame.format), frame.width,
                                     frame.height, AV_PIX_FMT_RGB24, SWS_BICUBIC, nullptr, nullptr, nullptr));
  if (!scale) throw std::runtime_error("cannot convert a decoded frame to RGB");
  out.width = frame.width;
  out.height = frame.height;
  out.rgb.assign(size_t(frame.width) * frame.height * 3, 0);
  uint8_t* planes[] = {out.rgb.data()};
  const int strides[] = {3 * frame.width};
  sws_scale(scale.get(), frame.data, frame.linesize, 0, frame.height, planes, strides);
}

}  // namespace

int VideoProbe::count(ProbedStream::Kind kind) const {
  int n = 0;
  for (const ProbedStream& s : streams) n += s.kind == kind;
  return n;
}

const ProbedStream* VideoProbe::first(ProbedStream::Kind kind) const {
  for (const ProbedStream& s : streams)
    if (s.kind == kind) return &s;
  return nullptr;
}

VideoProbe probeVideo(const std::string& path) {
  ffmpeg::Input input = ffmpeg::openInput(path);
  VideoProbe probe;
  probe.container = input->iformat->name;
  if (input->duration != AV_NOPTS_VALUE) probe.durationSeconds = input->duration / double(AV_TIME_BASE);
  for (unsigned i = 0; i < input->nb_streams; ++i) {
    const AVStream& st = *input->streams[i];
    ProbedStream s;
    s.kind = kindOf(st.codecpar->codec_type);
    s.codec = avcodec_get_name(st.codecpar->codec_id);
    s.width = st.codecpar->width;
    s.height = st.codecpar->height;
    const AVRational rate = st.avg_frame_rate.num > 0 ? st.avg_frame_rate : st.r_frame_rate;
    if (rate.num > 0 && rate.den > 0) s.fps = av_q2d(rate);
    probe.streams.push_back(s);
  }

  ffmpeg::Packet packet(av_packet_alloc());
  for (;;) {
    const int r = av_read_frame(input.get(), packet.get());
    if (r == AVERROR_EOF) break;
    ffmpeg::check(r, "cannot read " + path);
    const AVStream& st = *input->streams[packet->stream_index];
    ProbedStream& s = probe.streams[packet->stream_index];
    ++s.packets;
    if (s.kind == ProbedStream::Kind::Subtitle) {
      const double tb = av_q2d(st.time_base);
      const int64_t pts = packet->pts != AV_NOPTS_VALUE ? packet->pts : packet->dts;
      s.subtitles.push_back({pts * tb, (pts + packet->duration) * tb,
                             std::string(reinterpret_cast<const char*>(packet->data), size_t(packet->size))});
    }
    av_packet_unref(packet.get());
  }
  return probe;
}

bool decodeFrame(const std::string& path, int index, ImageRGB8& out) {
  if (index < 0) return false;
  ffmpeg::Input input = ffmpeg::openInput(path);
  const AVCodec* codec = nullptr;
  const int stream = av_find_best_stream(input.get(), AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
  ffmpeg::check(stream, "no video stream in " + path);
  ffmpeg::CodecContext decoder(avcodec_alloc_context3(codec));
  ffmpeg::check(avcodec_parameters_to_context(decoder.get(), input->streams[stream]->codecpar),
                "cannot set up the decoder for " + path);
  ffmpeg::check(avcodec_open2(decoder.get(), codec, nullptr), "cannot open the decoder for " + path);

  ffmpeg::Packet packet(av_packet_alloc());
  ffmpeg::Frame frame(av_frame_alloc());
  int decoded = 0;
  // Receives what the decoder has; true once frame `index` is converted.
  auto drain = [&]() {
    for (;;) {
      const int r = avcodec_receive_frame(decoder.get(), frame.get());
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return false;
      ffmpeg::check(r, "cannot decode " + path);
      if (decoded++ == index) {
        toRGB(*frame, out);
        return true;
      }
      av_frame_unref(frame.get());
    }
  };
  for (;;) {
    const int r = av_read_frame(input.get(), packet.get());
    if (r == AVERROR_EOF) break;
    ffmpeg::check(r, "cannot read " + path);
    if (packet->stream_index == stream) {
      ffmpeg::check(avcodec_send_packet(decoder.get(), packet.get()), "cannot decode " + path);
      av_packet_unref(packet.get());
      if (drain()) return true;
    } else {
      av_packet_unref(packet.get());
    }
  }
  ffmpeg::check(avcodec_send_packet(decoder.get(), nullptr), "cannot flush the decoder of " + path);
  return drain();
}

}  // namespace farm
