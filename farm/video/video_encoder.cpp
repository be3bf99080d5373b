#include "farm/video/video_encoder.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "farm/core/version.h"
#include "farm/image/image.h"
#include "farm/video/ffmpeg_handles.h"

extern "C" {
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
}

namespace farm {

namespace {

constexpr AVRational kMilliseconds{1, 1000};

struct SubtitleCueToWrite {
  double start, end;
  std::string text;
};

// The subrip encoder takes an ASS dialogue event:
// "ReadOrder,Layer,Style,Name,MarginL,MarginR,MarginV,Effect,Text", with "\N"
// for a new line.
std::string assDialogue(const std::string& utf8, int readOrder) {
  std::string text;
  for (char c : utf8) {
    if (c == '\r') continue;
    if (c == '\n')
      text += "\\N";
    else
      text += c;
  }
  return std::to_string(readOrder) + ",0,Default,,0,0,0,," + text;
}

// The subrip encoder parses its input as ASS and needs a script header; this
// one's Default style is FFmpeg's defaults, so the SubRip text gets no tags.
constexpr char kAssHeader[] =
    "[Script Info]\n"
    "ScriptType: v4.00+\n"
    "PlayResX: 384\n"
    "PlayResY: 288\n"
    "\n"
    "[V4+ Styles]\n"
    "Format: Name, Fontname, Fontsize, PrimaryColour, SecondaryColour, OutlineColour, BackColour, Bold, Italic, "
    "Underline, StrikeOut, ScaleX, ScaleY, Spacing, Angle, BorderStyle, Outline, Shadow, Alignment, MarginL, "
    "MarginR, MarginV, Encoding\n"
    "Style: Default,Arial,16,&Hffffff,&Hffffff,&H0,&H0,0,0,0,0,100,100,0,0,1,1,0,2,10,10,10,1\n"
    "\n"
    "[Events]\n"
    "Format: Layer, Start, End, Style, Name, MarginL, MarginR, MarginV, Effect, Text\n";

}  // namespace

std::string partialVideoPath(const std::string& outputPath) {
  const std::filesystem::path out(outputPath);
  const std::string ext = out.has_extension() ? out.extension().string() : std::string(".mkv");
  return (out.parent_path() / ("." + out.stem().string() + ".partial-" + std::to_string(::getpid()) + ext)).string();
}

namespace {
// A reserved tag's value in the header: a marker the fill finds, padded to its size.
std::string reservedPlaceholder(const std::string& key) {
  std::string p = "volfarm-reserved:" + key + ":";
  p.resize(kReservedTagBytes, '.');
  return p;
}

// Overwrites the placeholder of `key` in the file (the header: its first
// megabytes) with `value` padded with NUL bytes, as Matroska lets strings end:
// the same length, so nothing moves.
void fillReservedTag(const std::string& path, const std::string& key, const std::string& value) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  std::string head(size_t(4) << 20, '\0');
  f.read(head.data(), std::streamsize(head.size()));
  head.resize(size_t(f.gcount()));
  const size_t at = head.find(reservedPlaceholder(key));
  if (!f.good() && !f.eof()) throw std::runtime_error("cannot read " + path + " to fill the tag " + key);
  if (at == std::string::npos) throw std::runtime_error(path + ": the reserved tag " + key + " is not in the header");
  std::string padded = value;
  padded.resize(kReservedTagBytes, '\0');
  f.clear();
  f.seekp(std::streamoff(at));
  f.write(padded.data(), std::streamsize(padded.size()));
  if (!f) throw std::runtime_error("cannot write the tag " + key + " into " + path);
}
}  // namespace

struct VideoEncoder::State {
  std::string path, temporaryPath;
  int width = 0, height = 0;
  int64_t frames = 0;
  bool finished = false;
  AVPixelFormat pixelFormat = AV_PIX_FMT_YUV420P;
  AVRational frameTime{1, 25};  // one frame, the time base of frame indices
  bool copying = false;         // remux mode: no encoder

  AVFormatContext* output = nullptr;  // freed in the destructor (with its AVIO)
  ffmpeg::CodecContext video, subtitle;
  AVStream* videoStream = nullptr;
  AVStream* subtitleStream = nullptr;
  ffmpeg::Frame yuv = ffmpeg::Frame(av_frame_alloc());
  ffmpeg::Packet packet = ffmpeg::Packet(av_packet_alloc());
  ffmpeg::Scale toYuv;

  std::vector<std::pair<std::string, std::string>> metadata;  // the header's tags, in order
  std::vector<std::pair<std::string, std::string>> reserved;  // key, value to fill at finish
  bool headerWritten = false;
  // writeAtFinish: the encoded packets (in the codec's time base) until the header is written.
  std::string spoolPath;
  std::FILE* spool = nullptr;
  std::vector<SubtitleCueToWrite> pendingCues;  // sorted by start
  int cuesWritten = 0;
  double videoWrittenUpTo = -1e300;  // seconds, dts of the last video packet written

  ~State() {
    if (spool) std::fclose(spool);
    if (!spoolPath.empty()) std::remove(spoolPath.c_str());
    if (output) {
      if (output->pb) avio_closep(&output->pb);
      avformat_free_context(output);
    }
    if (!finished && !temporaryPath.empty()) {
      std::error_code ignored;
      if (std::filesystem::remove(temporaryPath, ignored))
        spdlog::info("video: discarded unfinished {} ({} frames)", path, frames);
    }
  }

  // The video stream of a segment copied without re-encoding (copy mode).
  void addCopiedStream(const std::string& from, AVRational frameRate) {
    ffmpeg::Input first = ffmpeg::openInput(from);
    const int index =
        ffmpeg::check(av_find_best_stream(first.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0), "no video stream in " + from);
    videoStream = avformat_new_stream(output, nullptr);
    if (!videoStream) throw std::runtime_error("cannot add a video stream");
    ffmpeg::check(avcodec_parameters_copy(videoStream->codecpar, first->streams[index]->codecpar),
                  "cannot copy the codec parameters of " + from);
    videoStream->codecpar->codec_tag = 0;
    videoStream->time_base = frameTime;
    videoStream->avg_frame_rate = frameRate;
    if (videoStream->codecpar->width != width || videoStream->codecpar->height != height)
      throw std::invalid_argument(from + " is " + std::to_string(videoStream->codecpar->width) + "x" +
                                  std::to_string(videoStream->codecpar->height) + ", not " + std::to_string(width) +
                                  "x" + std::to_string(height));
  }

  // An H.264 encoder and its stream: yuv420p at the job's bit rate, or for a
  // lossless segment libx264rgb at qp 0 (the exact RGB pixels; preset
  // ultrafast: a quarter of FFV1's encoding time and half its decoding, for
  // files about 1.5x FFV1's, bench_scheduler's chunking rows); or for a raw
  // segment no compression at all (rawvideo of the yuv420p frames).
  void addEncodedStream(AVRational frameRate, int64_t bitrate, const VideoEncoderOptions& options) {
    if (options.lossless && options.raw) throw std::invalid_argument("a video is lossless RGB or raw yuv420p, not both");
    const AVCodec* codec = options.raw        ? avcodec_find_encoder(AV_CODEC_ID_RAWVIDEO)
                           : options.lossless ? avcodec_find_encoder_by_name("libx264rgb")
                                              : avcodec_find_encoder(AV_CODEC_ID_H264);
    if (!codec)
      throw std::runtime_error(options.raw        ? "no rawvideo encoder in this FFmpeg"
                               : options.lossless ? "no lossless RGB H.264 encoder (libx264rgb) in this FFmpeg"
                                                  : "no H.264 encoder in this FFmpeg (libx264 expected)");
    pixelFormat = options.lossless ? AV_PIX_FMT_BGR0 : AV_PIX_FMT_YUV420P;
    video.reset(avcodec_alloc_context3(codec));
    AVCodecContext& v = *video;
    v.width = width;
    v.height = height;
    v.pix_fmt = pixelFormat;
    v.framerate = frameRate;
    v.time_base = frameTime;  // pts = frame index
    v.thread_count = options.threads;
    if (output->oformat->flags & AVFMT_GLOBALHEADER) v.flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    if (options.lossless) {
      ffmpeg::check(av_opt_set(v.priv_data, "preset", "ultrafast", 0), "libx264rgb does not know preset ultrafast");
      ffmpeg::check(av_opt_set(v.priv_data, "qp", "0", 0), "libx264rgb does not take qp 0");
    } else {
      // What swscale produces by default: BT.601, limited range; say so to players.
      v.colorspace = AVCOL_SPC_SMPTE170M;
      v.color_range = AVCOL_RANGE_MPEG;
    }
    if (!options.lossless && !options.raw) {
      v.bit_rate = bitrate;
      ffmpeg::check(av_opt_set(v.priv_data, "preset", options.preset.c_str(), 0),
                    "libx264 does not know the preset \"" + options.preset + "\"");
    }
    ffmpeg::check(avcodec_open2(&v, codec, nullptr), options.raw        ? "cannot open the rawvideo encoder"
                                                     : options.lossless ? "cannot open the lossless H.264 encoder"
                                                                        : "cannot open the H.264 encoder");
    videoStream = avformat_new_stream(output, nullptr);
    if (!videoStream) throw std::runtime_error("cannot add a video stream");
    videoStream->time_base = v.time_base;
    videoStream->avg_frame_rate = frameRate;
    ffmpeg::check(avcodec_parameters_from_context(videoStream->codecpar, &v), "cannot describe the video stream");
    // Matroska names raw pixels by a FourCC (V_UNCOMPRESSED + ColourSpace): I420.
    if (options.raw) videoStream->codecpar->codec_tag = avcodec_pix_fmt_to_codec_tag(pixelFormat);
  }

  void writeCue(const SubtitleCueToWrite& cue) {
    const std::string line = assDialogue(cue.text, cuesWritten);
    AVSubtitleRect rect{};
    rect.type = SUBTITLE_ASS;
    rect.ass = const_cast<char*>(line.c_str());
    AVSubtitleRect* rects[] = {&rect};
    const int64_t startMs = std::llround(cue.start * 1000), endMs = std::llround(cue.end * 1000);
    AVSubtitle sub{};
    sub.num_rects = 1;
    sub.rects = rects;
    sub.start_display_time = 0;  // relative to pts; the encoder insists on 0
    sub.end_display_time = uint32_t(std::max<int64_t>(0, endMs - startMs));
    sub.pts = av_rescale_q(startMs, kMilliseconds, AV_TIME_BASE_Q);

    std::vector<uint8_t> buffer(line.size() * 4 + 1024);
    const int size = ffmpeg::check(avcodec_encode_subtitle(subtitle.get(), buffer.data(), int(buffer.size()), &sub),
                                   "cannot encode subtitle \"" + cue.text + "\"");
    // Its own packet: cues go out while a video packet waits in `packet`.
    ffmpeg::Packet cuePacket(av_packet_alloc());
    ffmpeg::check(cuePacket ? av_new_packet(cuePacket.get(), size) : AVERROR(ENOMEM), "out of memory for a subtitle packet");
    std::copy(buffer.begin(), buffer.begin() + size, cuePacket->data);
    cuePacket->pts = cuePacket->dts = startMs;
    cuePacket->duration = endMs - startMs;
    cuePacket->stream_index = subtitleStream->index;
    av_packet_rescale_ts(cuePacket.get(), kMilliseconds, subtitleStream->time_base);
    ffmpeg::check(av_interleaved_write_frame(output, cuePacket.get()),
                  "cannot write a subtitle packet to " + temporaryPath);
    ++cuesWritten;
    spdlog::debug("video: subtitle {:.3f}-{:.3f} s \"{}\"", cue.start, cue.end, cue.text);
  }

  // Cues due by `seconds` go out before the video packet at that time, so the
  // muxer's interleaving queue stays short.
  void writeCuesUpTo(double seconds) {
    auto due = pendingCues.begin();
    while (due != pendingCues.end() && due->start <= seconds) writeCue(*due++);
    pendingCues.erase(pendingCues.begin(), due);
  }

  // Sends a frame (nullptr: end of stream) and writes every packet it yields.
  void encode(const AVFrame* frame) {
    ffmpeg::check(avcodec_send_frame(video.get(), frame), "cannot encode a video frame");
    for (;;) {
      const int r = avcodec_receive_packet(video.get(), packet.get());
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      ffmpeg::check(r, "cannot encode a video frame");
      if (spool) {
        spoolPacket();
        continue;
      }
      av_packet_rescale_ts(packet.get(), video->time_base, videoStream->time_base);
      packet->stream_index = videoStream->index;
      writeVideoPacket();
    }
  }

  // The header with every tag: the given ones, the reserved placeholders, the build's.
  void writeHeader() {
    for (const auto& [key, value] : metadata) av_dict_set(&output->metadata, key.c_str(), value.c_str(), 0);
    for (const auto& [key, value] : reserved)
      av_dict_set(&output->metadata, key.c_str(), reservedPlaceholder(key).c_str(), 0);
    // The build that made the file: Matroska's writing application (mkvinfo, mediainfo)
    // and a tag that ffprobe shows.
    av_dict_set(&output->metadata, "encoding_tool", ("volfarm " + versionString()).c_str(), 0);
    av_dict_set(&output->metadata, "VOLFARM_VERSION", versionString().c_str(), 0);
    AVDictionary* muxerOptions = nullptr;
    if (!reserved.empty()) av_dict_set(&muxerOptions, "write_crc32", "0", 0);
    const int header = avformat_write_header(output, &muxerOptions);
    av_dict_free(&muxerOptions);
    ffmpeg::check(header, "cannot write the Matroska header of " + path);
    headerWritten = true;
  }

  // One packet of `packet` into the spool: its times, flags and bytes.
  struct SpooledPacket {
    int64_t pts, dts, duration;
    int32_t flags, size;
  };
  void spoolPacket() {
    const SpooledPacket h{packet->pts, packet->dts, packet->duration, packet->flags, packet->size};
    const bool written = std::fwrite(&h, sizeof h, 1, spool) == 1 &&
                         std::fwrite(packet->data, 1, size_t(packet->size), spool) == size_t(packet->size);
    av_packet_unref(packet.get());
    if (!written) throw std::runtime_error("cannot write the packets of " + path + " to " + spoolPath);
  }
  // The spooled packets into the file, as encode() writes them without a spool.
  void writeSpool() {
    if (std::fflush(spool) != 0 || std::fseek(spool, 0, SEEK_SET) != 0)
      throw std::runtime_error("cannot read back " + spoolPath);
    for (SpooledPacket h; std::fread(&h, sizeof h, 1, spool) == 1;) {
      ffmpeg::check(av_new_packet(packet.get(), h.size), "out of memory for a video packet");
      if (std::fread(packet->data, 1, size_t(h.size), spool) != size_t(h.size))
        throw std::runtime_error("cannot read back " + spoolPath);
      packet->pts = h.pts, packet->dts = h.dts, packet->duration = h.duration, packet->flags = h.flags;
      av_packet_rescale_ts(packet.get(), video->time_base, videoStream->time_base);
      packet->stream_index = videoStream->index;
      writeVideoPacket();
    }
    if (std::ferror(spool)) throw std::runtime_error("cannot read back " + spoolPath);
    std::fclose(std::exchange(spool, nullptr));
    std::remove(spoolPath.c_str());
    spoolPath.clear();
  }

  // Writes `packet` (in the stream's time base), with the cues due before it.
  void writeVideoPacket() {
    videoWrittenUpTo = packet->dts * av_q2d(videoStream->time_base);
    if (subtitleStream) writeCuesUpTo(videoWrittenUpTo);
    ffmpeg::check(av_interleaved_write_frame(output, packet.get()), "cannot write a video packet to " + temporaryPath);
  }
};

VideoEncoder::VideoEncoder() = default;
VideoEncoder::~VideoEncoder() = default;

bool VideoEncoder::isOpen() const { return state_ && !state_->finished; }
int64_t VideoEncoder::framesAdded() const { return state_ ? state_->frames : 0; }
const std::string& VideoEncoder::temporaryPath() const {
  static const std::string none;
  return isOpen() ? state_->temporaryPath : none;
}

void VideoEncoder::open(const std::string& path, int width, int height, double fps, int64_t bitrate,
                        const VideoEncoderOptions& options) {
  if (isOpen()) throw std::logic_error("VideoEncoder::open: already open on " + state_->path);
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw std::invalid_argument("H.264 yuv420p needs even width and height, got " + std::to_string(width) + "x" +
                                std::to_string(height));
  if (!(fps > 0) || !std::isfinite(fps)) throw std::invalid_argument("video fps must be positive, got " + std::to_string(fps));
  if (bitrate <= 0) throw std::invalid_argument("video bit rate must be positive, got " + std::to_string(bitrate));

  ffmpeg::routeLogsToSpdlog();
  auto s = std::make_unique<State>();
  s->path = path;
  s->width = width;
  s->height = height;

  ffmpeg::check(avformat_alloc_output_context2(&s->output, nullptr, "matroska", nullptr),
                "cannot create a Matroska container");

  const AVRational frameRate = av_d2q(fps, 1000000);
  s->frameTime = av_inv_q(frameRate);
  s->copying = !options.copyCodecFrom.empty();
  if (s->copying && options.writeAtFinish)
    throw std::invalid_argument("VideoEncoder::open: writeAtFinish is for encoding, not for copying segments");
  if (s->copying)
    s->addCopiedStream(options.copyCodecFrom, frameRate);
  else
    s->addEncodedStream(frameRate, bitrate, options);

  if (options.subtitles) {
    const AVCodec* subrip = avcodec_find_encoder(AV_CODEC_ID_SUBRIP);
    if (!subrip) throw std::runtime_error("no SubRip subtitle encoder in this FFmpeg");
    s->subtitle.reset(avcodec_alloc_context3(subrip));
    s->subtitle->time_base = kMilliseconds;
    // Owned (and freed) by the codec context, so it must come from av_malloc.
    s->subtitle->subtitle_header = static_cast<uint8_t*>(av_mallocz(sizeof kAssHeader));
    if (!s->subtitle->subtitle_header) throw std::runtime_error("out of memory for the subtitle header");
    std::copy(kAssHeader, kAssHeader + sizeof kAssHeader, s->subtitle->subtitle_header);
    s->subtitle->subtitle_header_size = int(sizeof kAssHeader - 1);
    ffmpeg::check(avcodec_open2(s->subtitle.get(), subrip, nullptr), "cannot open the SubRip encoder");
    s->subtitleStream = avformat_new_stream(s->output, nullptr);
    if (!s->subtitleStream) throw std::runtime_error("cannot add a subtitle stream");
    s->subtitleStream->time_base = kMilliseconds;
    ffmpeg::check(avcodec_parameters_from_context(s->subtitleStream->codecpar, s->subtitle.get()),
                  "cannot describe the subtitle stream");
  }

  if (!s->copying) {
  s->yuv->format = s->pixelFormat;
  s->yuv->width = width;
  s->yuv->height = height;
  ffmpeg::check(av_frame_get_buffer(s->yuv.get(), 0), "out of memory for a video frame");
  // RGB -> BGR0 is a lossless repack (point sampling, no scaling).
  s->toYuv.reset(sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height, s->pixelFormat,
                                options.lossless ? SWS_POINT : SWS_BICUBIC, nullptr, nullptr, nullptr));
  if (!s->toYuv) throw std::runtime_error("cannot set up the RGB to YUV conversion");
  }

  s->temporaryPath = partialVideoPath(path);
  ffmpeg::check(avio_open(&s->output->pb, s->temporaryPath.c_str(), AVIO_FLAG_WRITE),
                "cannot create " + path + " (its temporary " + s->temporaryPath + ")");
  s->metadata = options.metadata;
  for (const std::string& key : options.reservedTags) s->reserved.push_back({key, ""});
  if (options.writeAtFinish) {
    s->spoolPath = s->temporaryPath + ".packets";  // beside it: removed with it (".NAME.partial-...")
    s->spool = std::fopen(s->spoolPath.c_str(), "w+b");
    if (!s->spool) throw std::runtime_error("cannot create " + s->spoolPath + " for the packets of " + path);
  } else {
    s->writeHeader();
  }

  if (s->copying)
    spdlog::info("video: writing {} ({}x{}, {} fps, copying the H.264 segments{})", path, width, height, fps,
                 options.subtitles ? ", subtitles" : "");
  else if (options.lossless || options.raw)
    spdlog::info("video: writing {} ({}x{}, {} fps = {}/{}, {}{})", path, width, height, fps, frameRate.num, frameRate.den,
                 options.raw ? "raw yuv420p" : "lossless RGB H.264", options.subtitles ? ", subtitles" : "");
  else
    spdlog::info("video: writing {} ({}x{}, {} fps = {}/{}, {} bit/s, x264 preset {}{})", path, width, height, fps,
                 frameRate.num, frameRate.den, bitrate, options.preset, options.subtitles ? ", subtitles" : "");
  state_ = std::move(s);
}

void VideoEncoder::addFrame(const uint8_t* rgb24, int strideBytes) {
  if (!isOpen()) throw std::logic_error("VideoEncoder::addFrame: not open");
  State& s = *state_;
  if (s.copying) throw std::logic_error("VideoEncoder::addFrame: opened to copy segments");
  if (!rgb24) throw std::invalid_argument("VideoEncoder::addFrame: no pixels");
  const int stride = strideBytes > 0 ? strideBytes : 3 * s.width;
  ffmpeg::check(av_frame_make_writable(s.yuv.get()), "cannot reuse the video frame");
  const uint8_t* planes[] = {rgb24};
  const int strides[] = {stride};
  sws_scale(s.toYuv.get(), planes, strides, 0, s.height, s.yuv->data, s.yuv->linesize);
  s.yuv->pts = s.frames;
  s.encode(s.yuv.get());
  ++s.frames;
  spdlog::debug("video: frame {} of {}", s.frames, s.path);
}

void VideoEncoder::addFrame(const ImageRGB8& frame) {
  if (!isOpen()) throw std::logic_error("VideoEncoder::addFrame: not open");
  if (frame.width != state_->width || frame.height != state_->height ||
      frame.rgb.size() != size_t(frame.width) * frame.height * 3)
    throw std::invalid_argument("VideoEncoder::addFrame: frame is " + std::to_string(frame.width) + "x" +
                                std::to_string(frame.height) + ", the video " + std::to_string(state_->width) +
                                "x" + std::to_string(state_->height));
  addFrame(frame.rgb.data(), 3 * frame.width);
}

void VideoEncoder::addYuv420(const uint8_t* packed, size_t bytes) {
  if (!isOpen()) throw std::logic_error("VideoEncoder::addYuv420: not open");
  State& s = *state_;
  if (s.copying || s.pixelFormat != AV_PIX_FMT_YUV420P)
    throw std::logic_error("VideoEncoder::addYuv420: " + s.path + " does not take yuv420p frames");
  if (!packed || bytes != yuv420pBytes(s.width, s.height))
    throw std::invalid_argument("VideoEncoder::addYuv420: " + std::to_string(bytes) + " bytes, a " +
                                std::to_string(s.width) + "x" + std::to_string(s.height) + " yuv420p frame has " +
                                std::to_string(yuv420pBytes(s.width, s.height)));
  ffmpeg::check(av_frame_make_writable(s.yuv.get()), "cannot reuse the video frame");
  uint8_t* planes[4] = {};
  int strides[4] = {};
  ffmpeg::check(av_image_fill_arrays(planes, strides, packed, AV_PIX_FMT_YUV420P, s.width, s.height, 1),
                "cannot lay out a yuv420p frame");
  av_image_copy(s.yuv->data, s.yuv->linesize, const_cast<const uint8_t**>(planes), strides, AV_PIX_FMT_YUV420P, s.width,
                s.height);
  s.yuv->pts = s.frames;
  s.encode(s.yuv.get());
  ++s.frames;
}

void VideoEncoder::addSubtitle(double startSeconds, double endSeconds, const std::string& utf8Text) {
  if (!isOpen()) throw std::logic_error("VideoEncoder::addSubtitle: not open");
  State& s = *state_;
  if (!s.subtitleStream) throw std::logic_error("VideoEncoder::addSubtitle: opened without a subtitle stream");
  if (!(startSeconds >= 0) || !(endSeconds > startSeconds))
    throw std::invalid_argument("subtitle needs 0 <= start < end, got " + std::to_string(startSeconds) + " to " +
                                std::to_string(endSeconds));
  SubtitleCueToWrite cue{startSeconds, endSeconds, utf8Text};
  const auto at = std::upper_bound(s.pendingCues.begin(), s.pendingCues.end(), startSeconds,
                                   [](double t, const SubtitleCueToWrite& c) { return t < c.start; });
  s.pendingCues.insert(at, std::move(cue));
  if (s.headerWritten) s.writeCuesUpTo(s.videoWrittenUpTo);  // a late cue goes out now; the muxer reorders within its window
}

void VideoEncoder::appendEncoded(const std::string& segmentPath) {
  if (!isOpen()) throw std::logic_error("VideoEncoder::appendEncoded: not open");
  State& s = *state_;
  if (!s.copying) throw std::logic_error("VideoEncoder::appendEncoded: opened to encode, not to copy");
  ffmpeg::Input in = ffmpeg::openInput(segmentPath);
  const int index = ffmpeg::check(av_find_best_stream(in.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0),
                                  "no video stream in " + segmentPath);
  const AVStream& from = *in->streams[index];
  const AVCodecParameters& a = *from.codecpar;
  const AVCodecParameters& b = *s.videoStream->codecpar;
  if (a.codec_id != b.codec_id || a.width != b.width || a.height != b.height || a.format != b.format ||
      a.extradata_size != b.extradata_size ||
      (a.extradata_size > 0 && std::memcmp(a.extradata, b.extradata, size_t(a.extradata_size)) != 0))
    throw std::invalid_argument(segmentPath + " was encoded with other codec parameters than " + s.path +
                                "'s first segment: it cannot be joined without re-encoding");
  // Segment pts -> frame indices -> indices after the frames so far. Matroska
  // keeps no decode times, so they are made anew: packet n of the segment
  // decodes at first + n - kMaxReorder, never after its pts (H.264 reorders
  // at most 16 frames) and always after the previous segment's packets.
  constexpr int64_t kMaxReorder = 16;
  const int64_t first = s.frames;
  int64_t last = first - 1, decodeIndex = 0;
  for (;;) {
    const int r = av_read_frame(in.get(), s.packet.get());
    if (r == AVERROR_EOF) break;
    ffmpeg::check(r, "cannot read " + segmentPath);
    if (s.packet->stream_index != index) {
      av_packet_unref(s.packet.get());
      continue;
    }
    if (s.packet->pts == AV_NOPTS_VALUE) throw std::runtime_error(segmentPath + ": a video packet without a time");
    s.packet->pts = first + av_rescale_q_rnd(s.packet->pts, from.time_base, s.frameTime, AV_ROUND_NEAR_INF);
    s.packet->dts = first + decodeIndex++ - kMaxReorder;
    s.packet->duration = 1;
    s.packet->pos = -1;
    last = std::max(last, s.packet->pts);
    av_packet_rescale_ts(s.packet.get(), s.frameTime, s.videoStream->time_base);
    s.packet->stream_index = s.videoStream->index;
    s.writeVideoPacket();
  }
  s.frames = last + 1;
}

void VideoEncoder::addTag(const std::string& key, const std::string& value) {
  if (!isOpen()) throw std::logic_error("VideoEncoder::addTag: not open");
  if (state_->headerWritten)
    throw std::logic_error("VideoEncoder::addTag: the header of " + state_->path + " is written (open it with writeAtFinish)");
  state_->metadata.push_back({key, value});
}

void VideoEncoder::setReservedTag(const std::string& key, const std::string& value) {
  if (!isOpen()) throw std::logic_error("VideoEncoder::setReservedTag: not open");
  if (value.size() > kReservedTagBytes)
    throw std::invalid_argument("video tag " + key + ": " + std::to_string(value.size()) + " bytes, more than the " +
                                std::to_string(kReservedTagBytes) + " reserved");
  for (auto& [k, v] : state_->reserved)
    if (k == key) {
      v = value;
      return;
    }
  throw std::invalid_argument("video tag " + key + " was not reserved when the file was opened");
}

void VideoEncoder::finish() {
  if (!isOpen()) throw std::logic_error("VideoEncoder::finish: not open");
  State& s = *state_;
  if (!s.copying) s.encode(nullptr);
  if (s.spool) {
    s.writeHeader();
    s.writeSpool();
  }
  if (s.subtitleStream) s.writeCuesUpTo(1e300);
  ffmpeg::check(av_write_trailer(s.output), "cannot finish " + s.temporaryPath);
  ffmpeg::check(avio_closep(&s.output->pb), "cannot close " + s.temporaryPath);
  for (const auto& [key, value] : s.reserved) fillReservedTag(s.temporaryPath, key, value);
  std::filesystem::rename(s.temporaryPath, s.path);
  s.finished = true;
  spdlog::info("video: wrote {} ({} frames, {} subtitles)", s.path, s.frames, s.cuesWritten);
}

}  // namespace farm
