#include "worker/compositing/wire_format.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "worker/compositing/pixel_rows.h"

namespace worker {

using farm::PartialImage;
using farm::Rect2i;
using farm::RGBA;

size_t pixelBytes(PixelEncoding encoding) {
  return encoding == PixelEncoding::Float16 ? 4 * sizeof(uint16_t) : 4 * sizeof(float);
}

size_t maxPieceBytes(const Rect2i& region, PixelEncoding encoding) {
  return kPieceHeaderBytes + size_t(region.area()) * pixelBytes(encoding);
}

size_t PieceHeader::pixelBytes() const { return size_t(rect.area()) * worker::pixelBytes(encoding); }

void writeHeader(const PieceHeader& h, uint8_t* out) {
  const Rect2i r = h.rect.empty() ? Rect2i{} : h.rect;
  const int32_t words[6] = {r.x0, r.y0, r.x1, r.y1, int32_t(h.encoding), 0};
  std::memcpy(out, words, kPieceHeaderBytes);
}

PieceHeader readHeader(const uint8_t* data, size_t bytes, const Rect2i& region) {
  if (bytes < kPieceHeaderBytes) throw std::runtime_error("compositing: truncated piece header");
  int32_t words[6];
  std::memcpy(words, data, kPieceHeaderBytes);
  PieceHeader h;
  h.rect = {words[0], words[1], words[2], words[3]};
  h.encoding = PixelEncoding(words[4]);
  if (h.encoding != PixelEncoding::Float32 && h.encoding != PixelEncoding::Float16)
    throw std::runtime_error("compositing: unknown pixel encoding " + std::to_string(words[4]));
  if (h.rect.empty()) {
    h.rect = {};
  } else if (!(h.rect.intersect(region) == h.rect)) {
    throw std::runtime_error("compositing: piece " + h.rect.toString() + " outside its region " + region.toString());
  }
  return h;
}

Rect2i occupiedWithin(const PixelView& image, const Rect2i& region) {
  const Rect2i r = image.rect.intersect(region);
  if (r.empty()) return {};
  Rect2i occ{r.x1, r.y1, r.x0, r.y0};
  // Dense rows stop at their first and last pixels: the scan costs what the
  // empty margins cost.
  for (int y = r.y0; y < r.y1; ++y) {
    const RGBA* row = image.at(r.x0, y);
    const int n = r.width();
    int first = 0;
    while (first < n && !(row[first].a > 0)) ++first;
    if (first == n) continue;
    int last = n - 1;
    while (!(row[last].a > 0)) --last;
    occ.x0 = std::min(occ.x0, r.x0 + first);
    occ.x1 = std::max(occ.x1, r.x0 + last + 1);
    occ.y0 = std::min(occ.y0, y);
    occ.y1 = y + 1;
  }
  return occ.empty() ? Rect2i{} : occ;
}

Rect2i occupiedWithin(const PartialImage& image, const Rect2i& region) { return occupiedWithin(viewOf(image), region); }

void packPixels(const PixelView& image, const Rect2i& rect, PixelEncoding encoding, uint8_t* out) {
  const size_t n = size_t(rect.width());
  for (int y = rect.y0; y < rect.y1; ++y) {
    const RGBA* row = image.at(rect.x0, y);
    if (encoding == PixelEncoding::Float32) {
      std::memcpy(out, row, n * sizeof(RGBA));
      out += n * sizeof(RGBA);
    } else {
      floatRowToHalf(row, reinterpret_cast<uint16_t*>(out), n);
      out += n * 4 * sizeof(uint16_t);
    }
  }
}

void packPiece(const PartialImage& image, const Rect2i& region, PixelEncoding encoding, std::vector<uint8_t>& out) {
  const PieceHeader h{occupiedWithin(image, region), encoding};
  out.resize(kPieceHeaderBytes + h.pixelBytes());
  writeHeader(h, out.data());
  packPixels(viewOf(image), h.rect, encoding, out.data() + kPieceHeaderBytes);
}

PartialImage unpackPiece(const uint8_t* data, size_t bytes, int width, int height, const Rect2i& region) {
  const PieceHeader h = readHeader(data, bytes, region);
  if (h.rect.empty()) return PartialImage(width, height, {});
  if (bytes != kPieceHeaderBytes + h.pixelBytes()) throw std::runtime_error("compositing: piece size mismatch");
  PartialImage img(width, height, h.rect);
  const uint8_t* src = data + kPieceHeaderBytes;
  const farm::PixelSpan<RGBA> px = img.pixels();
  if (h.encoding == PixelEncoding::Float32)
    std::memcpy(px.data(), src, px.size() * sizeof(RGBA));
  else
    halfRowToFloat(reinterpret_cast<const uint16_t*>(src), px.data(), px.size());
  return img;
}

}  // namespace worker
