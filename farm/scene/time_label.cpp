#include "farm/scene/time_label.h"

#include <cstdio>
#include <stdexcept>

namespace farm {

namespace {

// Walks the format once: writes the label into `out` (when not null) and
// returns the first problem found, or "".
std::string expand(const std::string& f, const TimeLabelValues& v, std::string* out) {
  for (size_t i = 0; i < f.size(); ++i) {
    const char c = f[i];
    if (c == '}') {
      if (i + 1 < f.size() && f[i + 1] == '}') {
        if (out) *out += '}';
        ++i;
        continue;
      }
      return "a single '}' at position " + std::to_string(i) + " (write }} for a brace)";
    }
    if (c != '{') {
      if (out) *out += c;
      continue;
    }
    if (i + 1 < f.size() && f[i + 1] == '{') {
      if (out) *out += '{';
      ++i;
      continue;
    }
    const size_t end = f.find('}', i);
    if (end == std::string::npos) return "'{' at position " + std::to_string(i) + " is not closed";
    const std::string name = f.substr(i + 1, end - i - 1);
    char buf[64];
    if (name == "step") {
      std::snprintf(buf, sizeof buf, "%d", v.step);
    } else if (name == "frame") {
      std::snprintf(buf, sizeof buf, "%d", v.frame);
    } else if (name == "time") {
      std::snprintf(buf, sizeof buf, "%g", v.time);
    } else if (name.size() == 8 && name.compare(0, 6, "time:.") == 0 && name[6] >= '0' && name[6] <= '9' &&
               name[7] == 'f') {
      std::snprintf(buf, sizeof buf, "%.*f", name[6] - '0', v.time);
    } else {
      return "unknown placeholder {" + name + "} (known: {step}, {time}, {time:.Nf} with N 0-9, {frame})";
    }
    if (out) *out += buf;
    i = end;
  }
  return "";
}

}  // namespace

std::string timeLabelFormatError(const std::string& format) { return expand(format, {}, nullptr); }

std::string timeLabelLiteral(const std::string& text) {
  std::string out;
  for (const char c : text) {
    out += c;
    if (c == '{' || c == '}') out += c;
  }
  return out;
}

std::string formatTimeLabel(const std::string& format, const TimeLabelValues& values) {
  std::string out;
  const std::string err = expand(format, values, &out);
  if (!err.empty()) throw std::invalid_argument("time label format \"" + format + "\": " + err);
  return out;
}

}  // namespace farm
