#include "farm/overlay/font.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <climits>

#ifndef VOLFARM_FONT_FILE
#define VOLFARM_FONT_FILE "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"
#endif

namespace farm {

std::string defaultFontPath() { return VOLFARM_FONT_FILE; }

std::u32string decodeUtf8(const std::string& s) {
  std::u32string out;
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    int extra = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
    char32_t cp = extra == 0 ? c : extra == 1 ? (c & 0x1f) : extra == 2 ? (c & 0x0f) : (c & 0x07);
    bool ok = extra >= 0 && i + size_t(extra) < s.size() + (extra == 0 ? 1 : 0);
    for (int k = 1; ok && k <= extra; ++k) {
      const unsigned char d = static_cast<unsigned char>(s[i + size_t(k)]);
      ok = (d >> 6) == 2;
      cp = (cp << 6) | (d & 0x3f);
    }
    if (!ok || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) {
      out += U'\ufffd';
      ++i;
      continue;
    }
    out += cp;
    i += size_t(extra) + 1;
  }
  return out;
}

struct Font::Impl {
  FT_Library library = nullptr;
  FT_Face face = nullptr;
  int size = 0;
  ~Impl() {
    if (face) FT_Done_Face(face);
    if (library) FT_Done_FreeType(library);
  }
  void setSize(int px) {
    if (px == size) return;
    if (FT_Set_Pixel_Sizes(face, 0, FT_UInt(px)) != 0) throw FontError("FreeType cannot size the font to " + std::to_string(px) + " px");
    size = px;
  }
};

Font::Font(const std::string& path) : impl_(std::make_unique<Impl>()), path_(path) {
  if (FT_Init_FreeType(&impl_->library) != 0) throw FontError("FreeType cannot start");
  if (FT_New_Face(impl_->library, path.c_str(), 0, &impl_->face) != 0)
    throw FontError(path + ": not a font FreeType can read, or no such file (install fonts-dejavu-core)");
}

Font::~Font() = default;

const Font::Glyph& Font::glyph(char32_t c, int px) {
  auto key = std::make_pair(px, c);
  auto it = cache_.find(key);
  if (it != cache_.end()) return it->second;
  impl_->setSize(px);
  FT_Face f = impl_->face;
  Glyph g;
  g.index = FT_Get_Char_Index(f, FT_ULong(c));  // 0: the font's "missing" glyph
  if (FT_Load_Glyph(f, g.index, FT_LOAD_DEFAULT) == 0 && FT_Render_Glyph(f->glyph, FT_RENDER_MODE_NORMAL) == 0) {
    const FT_Bitmap& b = f->glyph->bitmap;
    g.left = f->glyph->bitmap_left;
    g.top = f->glyph->bitmap_top;
    g.width = int(b.width);
    g.rows = int(b.rows);
    g.advance = int(f->glyph->advance.x);
    g.bitmap.resize(size_t(g.width) * g.rows);
    for (int y = 0; y < g.rows; ++y)
      for (int x = 0; x < g.width; ++x) g.bitmap[size_t(y) * g.width + x] = b.buffer[y * b.pitch + x];
  }
  return cache_.emplace(key, std::move(g)).first->second;
}

// Pen positions of every glyph and the horizontal extent of the line.
int Font::layout(const std::u32string& text, int px, std::vector<Placed>& placed, int& minX) {
  impl_->setSize(px);
  const bool kerning = FT_HAS_KERNING(impl_->face);
  placed.clear();
  long pen = 0;
  minX = INT_MAX;
  int maxX = INT_MIN;
  unsigned prev = 0;
  for (char32_t c : text) {
    if (c == U'\n' || c == U'\t') c = U' ';
    const Glyph& g = glyph(c, px);
    if (kerning && prev && g.index) {
      FT_Vector k;
      if (FT_Get_Kerning(impl_->face, prev, g.index, FT_KERNING_DEFAULT, &k) == 0) pen += k.x;
    }
    const int x0 = int(pen >> 6) + g.left;
    placed.push_back({&g, x0});
    minX = std::min({minX, x0, int(pen >> 6)});
    maxX = std::max({maxX, x0 + g.width, int((pen + g.advance) >> 6)});
    pen += g.advance;
    prev = g.index;
  }
  return placed.empty() ? 0 : maxX - minX;
}

int Font::measure(const std::string& utf8, int px) {
  std::vector<Placed> placed;
  int minX = 0;
  return layout(decodeUtf8(utf8), px, placed, minX);
}

TextBitmap Font::render(const std::string& utf8, int px) {
  impl_->setSize(px);
  const FT_Size_Metrics& m = impl_->face->size->metrics;
  const int ascender = int((m.ascender + 63) >> 6), descender = int((-m.descender + 63) >> 6);
  std::vector<Placed> placed;
  int minX = 0;
  const int width = layout(decodeUtf8(utf8), px, placed, minX);
  TextBitmap out;
  if (placed.empty()) return out;
  out.width = width;
  out.height = ascender + descender;
  out.baseline = ascender;
  out.coverage.assign(size_t(out.width) * out.height, 0);
  // The glyphs' coverage, added (saturating) where glyphs overlap.
  for (const Placed& p : placed) {
    const Glyph& g = *p.g;
    for (int y = 0; y < g.rows; ++y) {
      const int ty = out.baseline - g.top + y;
      if (ty < 0 || ty >= out.height) continue;
      for (int x = 0; x < g.width; ++x) {
        const int tx = p.x - minX + x;
        if (tx < 0 || tx >= out.width) continue;
        uint8_t& d = out.coverage[size_t(ty) * out.width + tx];
        d = uint8_t(std::min(255, int(d) + g.bitmap[size_t(y) * g.width + x]));
      }
    }
  }
  return out;
}

}  // namespace farm
