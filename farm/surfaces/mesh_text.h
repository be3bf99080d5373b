// Text helpers shared by the OBJ and ASCII PLY readers (internal).
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace farm::meshtext {

// Whitespace-separated tokens of one line.
inline std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

// "" when `s` is a whole finite number (stored in v), else the reason.
inline std::string number(const std::string& s, double& v) {
  char* end = nullptr;
  errno = 0;
  v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size()) return "'" + s + "' is not a number";
  if (!std::isfinite(v) || errno == ERANGE) return "'" + s + "' is not a finite number";
  return "";
}

// Splits text into lines (\n, \r\n or \r).
inline std::vector<std::string> lines(const std::string& text, size_t from = 0) {
  std::vector<std::string> out;
  std::string cur;
  for (size_t i = from; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n' || c == '\r') {
      out.push_back(cur);
      cur.clear();
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

}  // namespace farm::meshtext
