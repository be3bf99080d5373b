#include "farm/video/ffmpeg_handles.h"

#include <cstdarg>
#include <mutex>
#include <string_view>

#include <spdlog/spdlog.h>

namespace farm::ffmpeg {

std::string errorText(int code, const std::string& what) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, text, sizeof text);
  return what + ": " + text;
}

int check(int code, const std::string& what) {
  if (code < 0) throw std::runtime_error(errorText(code, what));
  return code;
}

namespace {

void logToSpdlog(void* object, int level, const char* format, va_list args) {
  if (level > av_log_get_level()) return;
  // FFmpeg prints a line in pieces; the prefix ("[libx264 @ 0x...]") goes on the first.
  thread_local int printPrefix = 1;
  char line[1024];
  av_log_format_line2(object, level, format, args, line, sizeof line, &printPrefix);
  std::string_view text(line);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.remove_suffix(1);
  if (text.empty()) return;
  if (level <= AV_LOG_ERROR)
    spdlog::error("ffmpeg: {}", text);
  else if (level <= AV_LOG_WARNING)
    spdlog::warn("ffmpeg: {}", text);
  else
    spdlog::debug("ffmpeg: {}", text);
}

}  // namespace

void routeLogsToSpdlog() {
  static std::once_flag once;
  std::call_once(once, [] { av_log_set_callback(logToSpdlog); });
}

Input openInput(const std::string& path) {
  routeLogsToSpdlog();
  AVFormatContext* raw = nullptr;
  check(avformat_open_input(&raw, path.c_str(), nullptr, nullptr), "cannot open video " + path);
  Input input(raw);
  check(avformat_find_stream_info(input.get(), nullptr), "cannot read the streams of " + path);
  return input;
}

}  // namespace farm::ffmpeg
