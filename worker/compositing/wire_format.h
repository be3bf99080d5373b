// The compositing wire format: one piece per planned transfer.
//
//   header (24 bytes, native endianness: all ranks of a job run the same build)
//     int32 x0, y0, x1, y1   the rectangle of pixels that follows (frame coordinates)
//     int32 encoding         0 = float32 RGBA, 1 = float16 RGBA
//     int32 reserved         0
//   pixels, row-major, top row first: premultiplied r, g, b, a per pixel
//
// Only the occupied rectangle (pixels with alpha > 0) of a piece is sent; an
// empty piece is a header with an empty rectangle. Premultiplied pixels with
// alpha 0 are exactly transparent, so dropping them loses nothing.
//
// Over MPI the header and the pixels travel as two messages (no pixel message
// for an empty piece): the receiver learns the rectangle first and receives
// the pixels where they belong (the final frame, at the root) or into a
// buffer of exactly their size, and a sender whose rectangle is one block of
// an image it composited sends it from there, unpacked (a piece of the
// caller's partial is copied into huge pages first: plan_executor.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "farm/image/image.h"
#include "worker/compositing/pixel_view.h"

namespace worker {

enum class PixelEncoding : int32_t { Float32 = 0, Float16 = 1 };

constexpr size_t kPieceHeaderBytes = 6 * sizeof(int32_t);

size_t pixelBytes(PixelEncoding encoding);
// Largest piece (header and pixels) of `region`.
size_t maxPieceBytes(const farm::Rect2i& region, PixelEncoding encoding);

struct PieceHeader {
  farm::Rect2i rect;
  PixelEncoding encoding = PixelEncoding::Float32;
  size_t pixelBytes() const;  // of the pixel part
};
void writeHeader(const PieceHeader& header, uint8_t* out);  // kPieceHeaderBytes
// Throws std::runtime_error for a short or malformed header, an unknown
// encoding, or a rect that leaves `region`.
PieceHeader readHeader(const uint8_t* data, size_t bytes, const farm::Rect2i& region);

// Smallest rect within `region` holding every pixel of `image` with alpha > 0.
farm::Rect2i occupiedWithin(const PixelView& image, const farm::Rect2i& region);
farm::Rect2i occupiedWithin(const farm::PartialImage& image, const farm::Rect2i& region);

// The pixels of `rect` (inside image.rect) in `encoding`, row-major, to `out`
// (header.pixelBytes() bytes).
void packPixels(const PixelView& image, const farm::Rect2i& rect, PixelEncoding encoding, uint8_t* out);

// The whole piece (header and pixels) in one buffer: what the two messages
// carry, for tests and tools that keep pieces in memory.
void packPiece(const farm::PartialImage& image, const farm::Rect2i& region, PixelEncoding encoding,
               std::vector<uint8_t>& out);
// Unpacks a piece of `bytes` bytes into an image of frame width x height.
// Throws std::runtime_error if it is malformed or its rect leaves `region`.
farm::PartialImage unpackPiece(const uint8_t* data, size_t bytes, int width, int height,
                               const farm::Rect2i& region);

}  // namespace worker
