#include "worker/compositing/wire_format.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "worker/compositing/half_float.h"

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

Rect2i occupiedWithin(const PartialImage& image, const Rect2i& region) {
  const Rect2i r = image.rect().intersect(region);
  if (r.empty()) return {};
  Rect2i occ{r.x1, r.y1, r.x0, r.y0};
  for (int y = r.y0; y < r.y1; ++y) {
    const RGBA* row = &image.at(r.x0, y);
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

void packPiece(const PartialImage& image, const Rect2i& region, PixelEncoding encoding, std::vector<uint8_t>& out) {
  const Rect2i r = occupiedWithin(image, region);
  out.resize(maxPieceBytes(r, encoding));
  const int32_t header[6] = {r.x0, r.y0, r.x1, r.y1, int32_t(encoding), 0};
  std::memcpy(out.data(), header, kPieceHeaderBytes);
  uint8_t* dst = out.data() + kPieceHeaderBytes;
  for (int y = r.y0; y < r.y1; ++y) {
    const RGBA* row = &image.at(r.x0, y);
    const size_t n = size_t(r.width());
    if (encoding == PixelEncoding::Float32) {
      std::memcpy(dst, row, n * sizeof(RGBA));
      dst += n * sizeof(RGBA);
    } else {
      for (size_t i = 0; i < n; ++i) {
        const uint16_t h[4] = {floatToHalf(row[i].r), floatToHalf(row[i].g), floatToHalf(row[i].b),
                               floatToHalf(row[i].a)};
        std::memcpy(dst, h, sizeof h);
        dst += sizeof h;
      }
    }
  }
}

PartialImage unpackPiece(const uint8_t* data, size_t bytes, int width, int height, const Rect2i& region) {
  if (bytes < kPieceHeaderBytes) throw std::runtime_error("compositing: truncated piece header");
  int32_t header[6];
  std::memcpy(header, data, kPieceHeaderBytes);
  const Rect2i r{header[0], header[1], header[2], header[3]};
  const auto encoding = PixelEncoding(header[4]);
  if (encoding != PixelEncoding::Float32 && encoding != PixelEncoding::Float16)
    throw std::runtime_error("compositing: unknown pixel encoding " + std::to_string(header[4]));
  if (r.empty()) return PartialImage(width, height, {});
  if (!(r.intersect(region) == r))
    throw std::runtime_error("compositing: piece " + r.toString() + " outside its region " + region.toString());
  if (bytes != maxPieceBytes(r, encoding)) throw std::runtime_error("compositing: piece size mismatch");
  PartialImage img(width, height, r);
  const uint8_t* src = data + kPieceHeaderBytes;
  std::vector<RGBA>& px = img.pixels();
  if (encoding == PixelEncoding::Float32) {
    std::memcpy(px.data(), src, px.size() * sizeof(RGBA));
  } else {
    for (RGBA& p : px) {
      uint16_t h[4];
      std::memcpy(h, src, sizeof h);
      src += sizeof h;
      p = {halfToFloat(h[0]), halfToFloat(h[1]), halfToFloat(h[2]), halfToFloat(h[3])};
    }
  }
  return img;
}

}  // namespace worker
