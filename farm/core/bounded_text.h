// The one cap on the length of what volfarm prints: a message (an error, a
// log line, a task's failure sent to the scheduler) holds at most
// kMaxMessageBytes, whatever a library put into it. A library's message can
// carry the bytes of a broken file (OpenVDB once reported a 1.8 GB map "name"
// read from a truncated .vdb), so text from outside is bounded where it
// enters a message, and the programs bound what they print once more.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace farm {

constexpr size_t kMaxMessageBytes = 400;

// `text` with runs of whitespace as one space, control bytes as '?', and cut
// to at most `maxBytes` (at a UTF-8 character boundary) with " ... (N bytes
// more)" at the end when it was longer.
std::string boundedText(std::string_view text, size_t maxBytes = kMaxMessageBytes);

}  // namespace farm
