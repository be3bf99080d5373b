#include <cstdio>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"

namespace farm {

std::string Vec3f::toString() const {
  char b[96];
  std::snprintf(b, sizeof b, "(%g, %g, %g)", x, y, z);
  return b;
}
std::string Vec3i::toString() const {
  char b[64];
  std::snprintf(b, sizeof b, "(%d, %d, %d)", x, y, z);
  return b;
}
std::string Bounds3i::toString() const { return "[" + lo.toString() + " .. " + hi.toString() + ")"; }
std::string Bounds3f::toString() const { return "[" + lo.toString() + " .. " + hi.toString() + "]"; }
std::string Rect2i::toString() const {
  char b[96];
  std::snprintf(b, sizeof b, "[%d,%d .. %d,%d)", x0, y0, x1, y1);
  return b;
}

std::string Color::toHex() const {
  auto byte = [](float v) { return int(clamp01(v) * 255.0f + 0.5f); };
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", byte(r), byte(g), byte(b));
  return buf;
}

bool Color::fromHex(const std::string& hex, Color& out) {
  if (hex.size() != 7 || hex[0] != '#') return false;
  unsigned v[3];
  for (int i = 0; i < 3; ++i) {
    unsigned x = 0;
    for (int k = 0; k < 2; ++k) {
      const char c = hex[1 + 2 * i + k];
      x <<= 4;
      if (c >= '0' && c <= '9') x |= unsigned(c - '0');
      else if (c >= 'a' && c <= 'f') x |= unsigned(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') x |= unsigned(c - 'A' + 10);
      else return false;
    }
    v[i] = x;
  }
  out = {v[0] / 255.0f, v[1] / 255.0f, v[2] / 255.0f};
  return true;
}

}  // namespace farm
