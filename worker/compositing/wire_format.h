// The compositing wire format: one message per image piece.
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
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "farm/image/image.h"

namespace worker {

enum class PixelEncoding : int32_t { Float32 = 0, Float16 = 1 };

constexpr size_t kPieceHeaderBytes = 6 * sizeof(int32_t);

size_t pixelBytes(PixelEncoding encoding);
// Largest message a piece of `region` can need: what a receiver posts.
size_t maxPieceBytes(const farm::Rect2i& region, PixelEncoding encoding);

// Smallest rect within `region` holding every pixel of `image` with alpha > 0.
farm::Rect2i occupiedWithin(const farm::PartialImage& image, const farm::Rect2i& region);

// Packs the occupied part of `image` within `region` into `out` (replaced).
void packPiece(const farm::PartialImage& image, const farm::Rect2i& region, PixelEncoding encoding,
               std::vector<uint8_t>& out);

// Unpacks a message of `bytes` bytes into an image of frame width x height.
// Throws std::runtime_error if it is malformed or its rect leaves `region`.
farm::PartialImage unpackPiece(const uint8_t* data, size_t bytes, int width, int height,
                               const farm::Rect2i& region);

}  // namespace worker
