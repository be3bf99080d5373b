// Owning handles for FFmpeg objects and FFmpeg error messages, shared by the
// encoder and the probe. Internal to farm/video (includes FFmpeg headers).
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

namespace farm::ffmpeg {

struct CodecContextDeleter {
  void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct FrameDeleter {
  void operator()(AVFrame* f) const { av_frame_free(&f); }
};
struct PacketDeleter {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct ScaleDeleter {
  void operator()(SwsContext* s) const { sws_freeContext(s); }
};
// An input opened with avformat_open_input.
struct InputDeleter {
  void operator()(AVFormatContext* f) const { avformat_close_input(&f); }
};

using CodecContext = std::unique_ptr<AVCodecContext, CodecContextDeleter>;
using Frame = std::unique_ptr<AVFrame, FrameDeleter>;
using Packet = std::unique_ptr<AVPacket, PacketDeleter>;
using Scale = std::unique_ptr<SwsContext, ScaleDeleter>;
using Input = std::unique_ptr<AVFormatContext, InputDeleter>;

// "what: FFmpeg's text for code".
std::string errorText(int code, const std::string& what);
// Throws std::runtime_error(errorText) when code < 0; returns code otherwise.
int check(int code, const std::string& what);

// FFmpeg's own log (libx264's banner, demuxer notes) goes to spdlog: its
// errors and warnings as such, everything else at debug. Once per process.
void routeLogsToSpdlog();

// Opens a file for reading with its stream info; throws std::runtime_error.
Input openInput(const std::string& path);

}  // namespace farm::ffmpeg
