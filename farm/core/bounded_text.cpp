#include "farm/core/bounded_text.h"

#include <algorithm>

namespace farm {

namespace {

bool isSpace(unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

// `s` without a UTF-8 character its end cuts in two.
void dropCutCharacter(std::string& s) {
  size_t lead = s.size();
  while (lead > 0 && (static_cast<unsigned char>(s[lead - 1]) & 0xC0) == 0x80) --lead;
  if (lead == 0 || !(static_cast<unsigned char>(s[lead - 1]) & 0x80)) return;
  const unsigned char b = static_cast<unsigned char>(s[lead - 1]);
  const size_t length = b >= 0xF0 ? 4 : b >= 0xE0 ? 3 : b >= 0xC0 ? 2 : 1;
  if (s.size() - (lead - 1) < length) s.resize(lead - 1);
}

}  // namespace

std::string boundedText(std::string_view text, size_t maxBytes) {
  std::string out;
  out.reserve(std::min(text.size(), maxBytes));
  // At most 16 times the cap is looked at: a message of gigabytes of blanks costs no time either.
  const size_t scan = std::min(text.size(), maxBytes * 16);
  size_t i = 0;
  bool space = false;
  for (; i < scan && out.size() < maxBytes; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (isSpace(c)) {
      space = true;
      continue;
    }
    if (space && !out.empty()) {
      out += ' ';
      if (out.size() == maxBytes) break;
    }
    space = false;
    out += (c < 0x20 || c == 0x7f) ? '?' : char(c);
  }
  while (i < scan && isSpace(static_cast<unsigned char>(text[i]))) ++i;
  if (i >= text.size()) return out;
  dropCutCharacter(out);
  return out + " ... (" + std::to_string(text.size() - i) + " bytes more)";
}

}  // namespace farm
