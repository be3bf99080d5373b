// PartialImage as a value type whose pixels may be borrowed (farm::PixelMemory):
// a borrowing image is cleared or left as the memory holds it, copies own
// their pixels, moves keep what they had, and the renderer writes into memory
// it is given the very pixels it renders into its own.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "farm/image/image.h"
#include "farm/render/frame_setup.h"
#include "farm/render/raycaster.h"
#include "tests/farm/test_scenes.h"

using farm::PartialImage;
using farm::PixelMemory;
using farm::Rect2i;
using farm::RGBA;

namespace {

std::vector<RGBA> garbage(size_t n) { return std::vector<RGBA>(n, RGBA{0.25f, 0.5f, 0.75f, 1.0f}); }

bool samePixels(const PartialImage& a, const PartialImage& b) {
  if (!(a.rect() == b.rect()) || a.pixels().size() != b.pixels().size()) return false;
  for (size_t i = 0; i < a.pixels().size(); ++i) {
    const RGBA &p = a.pixels()[i], &q = b.pixels()[i];
    if (p.r != q.r || p.g != q.g || p.b != q.b || p.a != q.a) return false;
  }
  return true;
}

}  // namespace

TEST(PartialImage, BorrowsMemoryThatHoldsItsRectAndClearsIt) {
  std::vector<RGBA> memory = garbage(64);
  const PartialImage img(16, 16, {2, 3, 10, 11}, PixelMemory{memory.data(), memory.size()});
  EXPECT_TRUE(img.borrowsPixels());
  EXPECT_EQ(img.pixels().data(), memory.data());
  for (const RGBA& p : img.pixels()) EXPECT_EQ(p.a, 0.0f);
  EXPECT_EQ(memory[63].a, 0.0f);  // 8 x 8 pixels: all of it
  // Too small: the image takes memory of its own and leaves the given one alone.
  std::vector<RGBA> small = garbage(63);
  const PartialImage own(16, 16, {2, 3, 10, 11}, PixelMemory{small.data(), small.size()});
  EXPECT_FALSE(own.borrowsPixels());
  EXPECT_EQ(small[0].a, 1.0f);
  EXPECT_EQ(own.pixels().size(), 64u);
  // An empty rect borrows nothing.
  EXPECT_FALSE(PartialImage(16, 16, {}, PixelMemory{memory.data(), memory.size()}).borrowsPixels());
}

TEST(PartialImage, BorrowingKeepsWhatTheMemoryHolds) {
  std::vector<RGBA> memory = garbage(16 * 16);
  const PartialImage frame = PartialImage::borrowing(16, 16, {0, 0, 16, 16}, PixelMemory{memory.data(), memory.size()});
  EXPECT_TRUE(frame.borrowsPixels());
  EXPECT_EQ(frame.at(15, 15).g, 0.5f);
  EXPECT_THROW(PartialImage::borrowing(16, 16, {0, 0, 16, 16}, PixelMemory{memory.data(), 255}), std::invalid_argument);
  EXPECT_THROW(PartialImage::borrowing(16, 16, {0, 0, 16, 16}, PixelMemory{nullptr, 256}), std::invalid_argument);
}

TEST(PartialImage, CopiesOwnMovesKeep) {
  std::vector<RGBA> memory = garbage(16);
  PartialImage borrowed(8, 8, {0, 0, 4, 4}, PixelMemory{memory.data(), memory.size()});
  borrowed.at(1, 1) = {0.1f, 0.2f, 0.3f, 0.4f};
  PartialImage copy = borrowed;
  EXPECT_FALSE(copy.borrowsPixels());
  EXPECT_NE(copy.pixels().data(), memory.data());
  EXPECT_TRUE(samePixels(copy, borrowed));
  copy.at(1, 1).a = 0.9f;  // the copy is its own
  EXPECT_EQ(memory[5].a, 0.4f);
  PartialImage assigned;
  assigned = borrowed;
  EXPECT_FALSE(assigned.borrowsPixels());
  EXPECT_TRUE(samePixels(assigned, borrowed));

  PartialImage moved = std::move(borrowed);
  EXPECT_TRUE(moved.borrowsPixels());
  EXPECT_EQ(moved.pixels().data(), memory.data());
  EXPECT_TRUE(borrowed.pixels().empty());  // NOLINT: a moved-from image is empty
  EXPECT_TRUE(borrowed.rect().empty());
  // An owned image moves its buffer: the pixels stay where they were.
  const RGBA* before = copy.pixels().data();
  PartialImage movedOwn;
  movedOwn = std::move(copy);
  EXPECT_EQ(movedOwn.pixels().data(), before);
  EXPECT_FALSE(movedOwn.borrowsPixels());
}

TEST(PartialImage, RendersIntoMemoryItIsGiven) {
  const auto v = farmtest::volumeOf(24, [](int i, int j, int k) {
    return std::exp(-0.02f * float((i - 12) * (i - 12) + (j - 11) * (j - 11) + (k - 13) * (k - 13)));
  });
  const farm::TransferTable tf = farmtest::gaussianTable(4, 0.1f, 0.6f, 0.5);
  farm::RenderSettings s;
  s.step = float(tf.step());
  const farm::Camera cam = farm::makeCamera({30, 60, 1}, v->info(), 48, 40);
  farm::RenderStats stats;
  const farm::Bounds3i all{{0, 0, 0}, v->brickGrid()};
  const PartialImage own = farm::renderPartial({v.get()}, cam, tf, s, all, stats);
  std::vector<RGBA> memory = garbage(48 * 40);
  const PartialImage in =
      farm::renderPartial({v.get()}, cam, tf, s, all, stats, {}, PixelMemory{memory.data(), memory.size()});
  EXPECT_TRUE(in.borrowsPixels());
  EXPECT_EQ(in.pixels().data(), memory.data());
  EXPECT_GT(farmtest::meanAlpha(own), 0.01);
  EXPECT_TRUE(samePixels(own, in));
}
