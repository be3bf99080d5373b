// The live preview's parts (docs/scheduler.md, "Live preview"): the shrunk
// frame against a double-precision area average, the PNG on the wire, rank
// 0's once-a-second throttle, the scheduler's store and farm-client's file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <thread>

#include "client/preview_file.h"
#include "farm/image/image_io.h"
#include "farm/image/preview_image.h"
#include "scheduler/job_previews.h"
#include "worker/report/frame_preview.h"

namespace fs = std::filesystem;
namespace pb = volfarm::wire;

namespace {

farm::ImageRGB8 pattern(int w, int h) {
  farm::ImageRGB8 img{w, h, std::vector<uint8_t>(size_t(w) * h * 3)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) img.rgb[(size_t(y) * w + x) * 3 + c] = uint8_t((x * 7 + y * 13 + c * 50 + (x ^ y)) % 256);
  return img;
}

// The reference: each output pixel the exact mean over its footprint, by
// integrating the source as a piecewise-constant function with fine steps.
double referenceMean(const farm::ImageRGB8& src, int ow, int oh, int ox, int oy, int c) {
  const double sx = double(src.width) / ow, sy = double(src.height) / oh;
  constexpr int kSteps = 64;
  double sum = 0;
  for (int j = 0; j < kSteps; ++j)
    for (int i = 0; i < kSteps; ++i) {
      const int x = std::min(src.width - 1, int((ox + (i + 0.5) / kSteps) * sx));
      const int y = std::min(src.height - 1, int((oy + (j + 0.5) / kSteps) * sy));
      sum += src.rgb[(size_t(y) * src.width + x) * 3 + c];
    }
  return sum / (kSteps * kSteps);
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("volfarm-preview-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

pb::FramePreview previewMessage(const farm::ImageRGB8& img, int index = 0) {
  const std::vector<unsigned char> png = farm::encodePng(img);
  pb::FramePreview p;
  p.set_index(index);
  p.set_width(img.width);
  p.set_height(img.height);
  p.set_png(png.data(), png.size());
  return p;
}

}  // namespace

TEST(PreviewImage, IsTheAreaMeanOfTheFrameAtMost320Wide) {
  // Odd sizes: a scale that is no whole number, a frame taller than wide, one only 1 row high after shrinking.
  for (auto [w, h] : std::vector<std::pair<int, int>>{{640, 360}, {1000, 563}, {333, 901}, {1917, 3}}) {
    const farm::ImageRGB8 src = pattern(w, h);
    const farm::ImageRGB8 p = farm::previewOf(src);
    ASSERT_EQ(p.width, 320) << w << "x" << h;
    EXPECT_EQ(p.height, std::max(1, int(std::lround(double(h) * 320 / w)))) << w << "x" << h;
    double worst = 0;
    for (int y = 0; y < p.height; y += 7)
      for (int x = 0; x < p.width; x += 5)
        for (int c = 0; c < 3; ++c)
          worst = std::max(worst, std::abs(p.rgb[(size_t(y) * p.width + x) * 3 + c] - referenceMean(src, p.width, p.height, x, y, c)));
    EXPECT_LE(worst, 0.5 + 256.0 / 64) << w << "x" << h;  // rounding, and the reference's own sampling step
  }
}

TEST(PreviewImage, AUniformFrameStaysUniformAndASmallOneIsKept) {
  farm::ImageRGB8 grey{777, 500, std::vector<uint8_t>(size_t(777) * 500 * 3, 201)};
  const farm::ImageRGB8 p = farm::previewOf(grey);
  for (uint8_t v : p.rgb) ASSERT_EQ(v, 201);
  const farm::ImageRGB8 small = pattern(64, 48);
  EXPECT_EQ(farm::previewOf(small).rgb, small.rgb);
  EXPECT_EQ(farm::previewOf(small).width, 64);
}

TEST(PreviewImage, ThePngOnTheWireDecodesToThePreview) {
  const farm::ImageRGB8 p = farm::previewOf(pattern(640, 360));
  const std::vector<unsigned char> png = farm::encodePng(p);
  const fs::path dir = scratch("png");
  const fs::path file = dir / "p.png";
  FILE* f = std::fopen(file.c_str(), "wb");
  std::fwrite(png.data(), 1, png.size(), f);
  std::fclose(f);
  const farm::ImageRGB8 back = farm::readPng(file.string());
  EXPECT_EQ(back.width, p.width);
  EXPECT_EQ(back.height, p.height);
  EXPECT_EQ(back.rgb, p.rgb);
  fs::remove_all(dir);
}

TEST(PreviewThrottle, TakesAtMostOneASecondAndAlwaysTheLast) {
  std::vector<int> taken;
  worker::PreviewThrottle t([&](int i, farm::ImageRGB8 img) {
    EXPECT_LE(img.width, 320);
    taken.push_back(i);
  }, 0.3);
  const farm::ImageRGB8 frame = pattern(400, 200);
  EXPECT_TRUE(t.due(false));
  for (int i = 0; i < 10; ++i) t.frameDone(i, frame, false);  // within 0.3 s: the first only
  // What a job asks before it makes a frame for the preview alone: not due, so not made.
  EXPECT_FALSE(t.due(false));
  EXPECT_TRUE(t.due(true));
  std::this_thread::sleep_for(std::chrono::milliseconds(350));
  EXPECT_TRUE(t.due(false));
  t.frameDone(10, frame, false);
  t.frameDone(11, frame, false);
  t.frameDone(12, frame, true);
  EXPECT_EQ(taken, (std::vector<int>{0, 10, 12}));
}

// The job's side: a hook built on the throttle says due() as the throttle
// does, and a plain callable is due for every frame.
TEST(PreviewThrottle, TheJobsHookAsksTheThrottleFirst) {
  auto throttle = std::make_shared<worker::PreviewThrottle>([](int, farm::ImageRGB8) {}, 60);
  const worker::FrameDoneCallback hook([throttle](bool last) { return throttle->due(last); },
                                       [throttle](int i, const farm::ImageRGB8& f, bool last) { throttle->frameDone(i, f, last); });
  const farm::ImageRGB8 frame = pattern(64, 32);
  ASSERT_TRUE(hook.due(false));
  hook(0, frame, false);
  EXPECT_FALSE(hook.due(false));  // a samples task then keeps no view and recolours nothing
  EXPECT_TRUE(hook.due(true));
  int calls = 0;
  const worker::FrameDoneCallback plain = [&calls](int, const farm::ImageRGB8&, bool) { ++calls; };
  EXPECT_TRUE(plain.due(false));
  EXPECT_FALSE(worker::FrameDoneCallback().due(true));
}

TEST(JobPreviews, KeepsTheLatestNumberedAndRefusesWhatIsNoSmallPng) {
  scheduler::JobPreviews previews;
  EXPECT_EQ(previews.seq(7), 0u);
  ASSERT_TRUE(previews.put(7, previewMessage(pattern(320, 180), 3)));
  const uint64_t first = previews.seq(7);
  EXPECT_GT(first, 0u);
  ASSERT_TRUE(previews.put(7, previewMessage(pattern(64, 48), 9)));
  EXPECT_GT(previews.seq(7), first);
  ASSERT_NE(previews.newerThan(7, first), nullptr);
  EXPECT_EQ(previews.newerThan(7, first)->index(), 9);
  EXPECT_EQ(previews.newerThan(7, previews.seq(7)), nullptr);
  pb::JobStatus s;
  previews.describe(7, s, false, 0);
  EXPECT_EQ(s.preview_seq(), previews.seq(7));
  EXPECT_FALSE(s.has_preview());
  previews.describe(7, s, true, first);
  EXPECT_TRUE(s.has_preview());
  // Too wide, a size that is not the PNG's, and no PNG at all: refused, the kept one stays.
  const uint64_t kept = previews.seq(7);
  EXPECT_FALSE(previews.put(7, previewMessage(pattern(321, 10))));
  pb::FramePreview lying = previewMessage(pattern(64, 48));
  lying.set_width(65);
  EXPECT_FALSE(previews.put(7, lying));
  pb::FramePreview junk;
  junk.set_width(1), junk.set_height(1), junk.set_png("not a png");
  EXPECT_FALSE(previews.put(7, junk));
  EXPECT_EQ(previews.seq(7), kept);
  // Bounded: the least recently updated job goes first.
  for (int64_t j = 100; j < 100 + int64_t(scheduler::JobPreviews::kMaxJobs); ++j) ASSERT_TRUE(previews.put(j, previewMessage(pattern(8, 8))));
  EXPECT_EQ(previews.seq(7), 0u);
  EXPECT_GT(previews.seq(100), 0u);
}

TEST(PreviewFile, WritesAtMostOnceASecondAtomicallyAndTheLastAtTheEnd) {
  const fs::path dir = scratch("file");
  client::PreviewFile file((dir / "live.png").string(), 0.5);
  pb::JobStatus s;
  s.set_preview_seq(1);
  *s.mutable_preview() = previewMessage(pattern(64, 48), 1);
  file.offer(s);
  EXPECT_EQ(file.written(), 1);
  EXPECT_EQ(farm::readPng((dir / "live.png").string()).rgb, pattern(64, 48).rgb);
  *s.mutable_preview() = previewMessage(pattern(32, 16), 2);
  file.offer(s);  // within 0.5 s: held
  EXPECT_EQ(file.written(), 1);
  s.clear_preview();
  file.offer(s);  // an event without a preview does not lose the held one
  file.flush();
  EXPECT_EQ(file.written(), 2);
  EXPECT_EQ(farm::readPng((dir / "live.png").string()).width, 32);
  // Nothing but the file: no temporary left beside it.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "live.png");
  }
  EXPECT_EQ(entries, 1);
  fs::remove_all(dir);
}
