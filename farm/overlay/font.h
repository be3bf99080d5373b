// Text rasterised by FreeType from a font file (by default DejaVu Sans from
// Debian's fonts-dejavu-core): anti-aliased coverage, kerning, UTF-8. No
// glyph is drawn by hand, so text is crisp at every size.
//
// Not thread-safe (one FreeType face): one Font per painter, used by one thread.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace farm {

// 8-bit coverage of a line of text; (0, 0) is the top left, the baseline at row `baseline`.
struct TextBitmap {
  int width = 0, height = 0, baseline = 0;
  std::vector<uint8_t> coverage;  // row-major
  uint8_t at(int x, int y) const { return coverage[size_t(y) * width + x]; }
};

class FontError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Font {
 public:
  // Throws FontError when the file is missing or not a font FreeType reads.
  explicit Font(const std::string& path);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  const std::string& path() const { return path_; }
  // The text at a pixel size (the font's em height in pixels). Lines are one line: '\n' is a space.
  TextBitmap render(const std::string& utf8, int pixelSize);
  // Width in pixels of render(utf8, pixelSize) without rasterising.
  int measure(const std::string& utf8, int pixelSize);

 private:
  struct Glyph {
    int left = 0, top = 0, width = 0, rows = 0, advance = 0;  // advance in 1/64 pixel
    unsigned index = 0;
    std::vector<uint8_t> bitmap;
  };
  struct Placed {
    const Glyph* g;
    int x;
  };
  const Glyph& glyph(char32_t c, int pixelSize);
  int layout(const std::u32string& text, int pixelSize, std::vector<Placed>& placed, int& minX);
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  std::map<std::pair<int, char32_t>, Glyph> cache_;
};

// The font built into farm-render: DejaVu Sans of fonts-dejavu-core (found at build time).
std::string defaultFontPath();

// Code points of UTF-8 text; malformed bytes become U+FFFD.
std::u32string decodeUtf8(const std::string& s);

}  // namespace farm
