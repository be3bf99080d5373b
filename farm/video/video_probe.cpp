#include "farm/video/video_probe.h"

#include <stdexcept>

#include "farm/image/image.h"
#include "farm/video/ffmpeg_handles.h"

extern "C" {
#include <libavutil/pixdesc.h>
}
#include "farm/video/video_reader.h"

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

std::vector<std::pair<std::string, std::string>> tagsOf(const AVFormatContext* input) {
  std::vector<std::pair<std::string, std::string>> tags;
  for (const AVDictionaryEntry* e = nullptr; (e = av_dict_get(input->metadata, "", e, AV_DICT_IGNORE_SUFFIX));) {
    std::string value = e->value;
    while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.pop_back();
    tags.push_back({e->key, value});
  }
  return tags;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> readVideoTags(const std::string& path) {
  return tagsOf(ffmpeg::openInput(path).get());
}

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
  probe.tags = tagsOf(input.get());
  for (unsigned i = 0; i < input->nb_streams; ++i) {
    const AVStream& st = *input->streams[i];
    ProbedStream s;
    s.kind = kindOf(st.codecpar->codec_type);
    s.codec = avcodec_get_name(st.codecpar->codec_id);
    s.width = st.codecpar->width;
    s.height = st.codecpar->height;
    if (s.kind == ProbedStream::Kind::Video)
      if (const char* f = av_get_pix_fmt_name(AVPixelFormat(st.codecpar->format))) s.pixelFormat = f;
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
  VideoFrameReader reader(path);
  for (;;) {
    if (!reader.next(out)) return false;
    if (reader.framesRead() == index + 1) return true;
  }
}

}  // namespace farm
