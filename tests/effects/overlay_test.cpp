// Overlays: FreeType text, the layout at any frame size, and the promise that
// overlays change pixels only inside the boxes they report, and count them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "farm/image/image_io.h"
#include "farm/overlay/job_overlays.h"
#include "farm/overlay/overlay_painter.h"

using namespace farm;
namespace fs = std::filesystem;

namespace {

OverlaySpec allOverlays() {
  OverlaySpec o;
  o.title = TitleOverlaySpec{"Taylor–Green vortex, |ω| (DejaVu Sans)", OverlayPosition::UpperCenter, {0.045f, {1, 1, 1}, true}, 1};
  o.timeLabel = TimeLabelSpec{"t = {time:.2f} s", 0, 0.1, OverlayPosition::UpperLeft, {}, 2};
  o.legend = LegendSpec{};
  o.legend->title = "|ω|";
  return o;
}

VolumeInfo info() {
  VolumeInfo v;
  v.name = "taylor-green";
  v.valueMin = 0;
  v.valueMax = 2;
  return v;
}

// Red above the middle of the range, blue below, opacity rising with the value.
ColorAlpha redOverBlue(float x) { return {x > 0.5f ? Color{1, 0, 0} : Color{0, 0, 1}, x}; }

PartialImage noise(int w, int h, unsigned seed) {
  PartialImage img = PartialImage::full(w, h);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  for (RGBA& p : img.pixels()) {
    p.a = u(rng);
    p.r = p.a * u(rng);
    p.g = p.a * u(rng);
    p.b = p.a * u(rng);
  }
  return img;
}

bool inAny(const std::vector<Rect2i>& boxes, int x, int y) {
  for (const Rect2i& b : boxes)
    if (x >= b.x0 && x < b.x1 && y >= b.y0 && y < b.y1) return true;
  return false;
}

bool same(const RGBA& a, const RGBA& b) { return a.r == b.r && a.g == b.g && a.b == b.b && a.a == b.a; }

fs::path outputDir() {
  const fs::path d = fs::path(VOLFARM_BINARY_DIR) / "tests" / "effects" / "overlays";
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Font, RastersTextByFreeType) {
  Font font(defaultFontPath());
  const TextBitmap a = font.render("Hg", 20), b = font.render("Hg", 40);
  ASSERT_GT(a.width, 10);
  EXPECT_GT(a.height, 18);
  EXPECT_NEAR(double(b.width) / a.width, 2.0, 0.25);
  EXPECT_EQ(a.width, font.measure("Hg", 20));
  int full = 0, partial = 0;
  for (uint8_t c : a.coverage) full += c == 255, partial += c > 0 && c < 255;
  EXPECT_GT(full, 10);     // solid stems
  EXPECT_GT(partial, 10);  // anti-aliased edges
  EXPECT_EQ(font.render("", 20).width, 0);
  EXPECT_THROW(Font("/no/such/font.ttf"), FontError);
}

TEST(Font, DecodesUtf8AndReplacesMalformedBytes) {
  EXPECT_EQ(decodeUtf8("aü³—€"), std::u32string(U"aü³—€"));
  EXPECT_EQ(decodeUtf8("a\xff" "b"), std::u32string(U"a\ufffdb"));
  EXPECT_EQ(decodeUtf8("\xe2\x82"), std::u32string(U"\ufffd\ufffd"));  // cut off
}

TEST(Overlays, ChangeOnlyPixelsInsideTheirBoxesAndCountThem) {
  for (const auto& [w, h] : {std::pair{320, 240}, std::pair{1920, 1080}, std::pair{640, 64}, std::pair{96, 96}}) {
    OverlayPainter painter(allOverlays(), info());
    const PartialImage before = noise(w, h, unsigned(w));
    PartialImage after = before;
    const OverlayResult r = painter.paint(after, {2.5, 7, redOverBlue});
    ASSERT_EQ(r.boxes.size(), 3u) << w << "x" << h;
    uint64_t changed = 0, changedInside = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool differs = !same(before.at(x, y), after.at(x, y));
        if (!inAny(r.boxes, x, y)) EXPECT_FALSE(differs) << "pixel " << x << "," << y << " outside every box";
        else changedInside += differs;
        changed += differs;
      }
    EXPECT_GT(changed, 0u);
    EXPECT_EQ(changed, changedInside);
    EXPECT_GE(r.pixels, changed);  // painted pixels; a few may be painted to the value they had
    EXPECT_LE(r.pixels, changed + changed / 50 + 10);
    // Boxes never overlap, even on narrow frames.
    for (size_t i = 0; i < r.boxes.size(); ++i)
      for (size_t j = i + 1; j < r.boxes.size(); ++j)
        EXPECT_TRUE(r.boxes[i].intersect(r.boxes[j]).empty()) << r.boxes[i].toString() << " " << r.boxes[j].toString();
  }
}

TEST(Overlays, TextScalesWithTheFrameAndStaysReadableWhenSmall) {
  OverlaySpec o;
  o.timeLabel = TimeLabelSpec{};
  OverlayPainter painter(o, info());
  auto labelHeight = [&](int w, int h) {
    PartialImage f = PartialImage::full(w, h);
    return painter.paint(f, {1, 0, nullptr}).boxes.at(0).height();
  };
  const int small = labelHeight(640, 480), big = labelHeight(1920, 1080), tiny = labelHeight(160, 120);
  EXPECT_NEAR(double(big) / small, 1080.0 / 480, 0.25);
  EXPECT_GE(tiny, kMinTextPixels);  // 3.5 % of 120 would be 4 pixels
  EXPECT_EQ(textPixels({}, 120), kMinTextPixels);
  EXPECT_EQ(textPixels({}, 1080), 38);
}

TEST(Overlays, TheLegendShowsTheFramesTransferFunction) {
  OverlaySpec o;
  o.legend = LegendSpec{};
  OverlayPainter painter(o, info());
  PartialImage f = PartialImage::full(400, 400);
  const Rect2i box = painter.paint(f, {0, 0, redOverBlue}).boxes.at(0);
  // Red (the upper half of the range) above blue: the value grows upwards.
  double redY = 0, blueY = 0;
  int red = 0, blue = 0;
  for (int y = box.y0; y < box.y1; ++y)
    for (int x = box.x0; x < box.x1; ++x) {
      const RGBA& p = f.at(x, y);
      if (p.a > 0.99f && p.r > 0.99f && p.g < 0.01f && p.b < 0.01f) redY += y, ++red;
      if (p.a > 0.99f && p.b > 0.99f && p.r < 0.01f && p.g < 0.01f) blueY += y, ++blue;
    }
  ASSERT_GT(red, 50);
  ASSERT_GT(blue, 50);
  EXPECT_LT(redY / red, blueY / blue);
  // The opacity curve rises with the value: more red (high opacity) than blue drawn.
  EXPECT_GT(red, blue);
}

TEST(Overlays, TheTimeLabelFollowsTheFrame) {
  OverlaySpec o;
  o.timeLabel = TimeLabelSpec{};
  OverlayPainter painter(o, info());
  PartialImage a = PartialImage::full(320, 240), b = a, c = a;
  painter.paint(a, {0, 0, nullptr});
  painter.paint(b, {3, 1, nullptr});
  painter.paint(c, {0, 2, nullptr});
  EXPECT_GT(maxAbsDifference(a, b), 0.5f);
  EXPECT_EQ(maxAbsDifference(a, c), 0.0f);  // same time, same label
}

TEST(Overlays, AJobWithoutOverlaysPaintsNothing) {
  JobSpec job;
  JobOverlays none(job, info());
  EXPECT_FALSE(none.any());
  PartialImage f = noise(64, 48, 3);
  const PartialImage before = f;
  EXPECT_EQ(none.paint(f, 0, 0, {}), 0u);
  EXPECT_EQ(maxAbsDifference(f, before), 0.0f);
}

TEST(Overlays, PartialFramesAreMadeWholeFirst) {
  OverlaySpec o;
  o.title = TitleOverlaySpec{"x", OverlayPosition::LowerRight, {}, 1};
  OverlayPainter painter(o, info());
  PartialImage f(200, 100, {10, 10, 50, 50});
  EXPECT_GT(painter.paint(f, {}).pixels, 0u);
  EXPECT_TRUE(f.rect() == (Rect2i{0, 0, 200, 100}));
}

// Frames to look at (docs/effects.md shows them): a dark and a light background, two sizes.
TEST(Overlays, WritesFramesToLookAt) {
  for (const auto& [w, h] : {std::pair{320, 240}, std::pair{1920, 1080}}) {
    OverlaySpec o = allOverlays();
    OverlayPainter painter(o, info());
    PartialImage f = PartialImage::full(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float v = float(x) / float(w);  // a ramp from transparent (background) to a light grey
        f.at(x, y) = {0.8f * v, 0.8f * v, 0.8f * v, v};
      }
    painter.paint(f, {2.5, 7, [](float x) { return GaussianTransfer::withDefaultColors(6, 0.04f, 0.5f)(x); }});
    const fs::path p = outputDir() / ("overlays_" + std::to_string(w) + "x" + std::to_string(h) + ".png");
    writePng(p.string(), toRGB8(f, {0.1f, 0.1f, 0.15f}));
    EXPECT_TRUE(fs::exists(p));
  }
}
