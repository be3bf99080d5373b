// Premultiplied invariants hold, and bad voxels never reach an image.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "farm/image/image_io.h"
#include "farm/render/frame_setup.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"
#include "tests/scratch_dir.h"

using namespace farm;

TEST(Invariants, AlphaNeverExceedsOneAndColourNeverExceedsAlpha) {
  auto vol = makeMarschnerLobb(48)->loadAll(0);
  for (float alpha : {0.1f, 1.0f})
    for (double step : {0.01, 0.5, 4.0})
      for (Shading sh : {Shading::None, Shading::Phong}) {
        RenderSettings s;
        s.shading = sh;
        s.earlyTermination = 1.0f;
        // Bright colours and overlapping curves: the Gaussian sum saturates.
        const auto tf = GaussianTransfer(6, 0.2f, std::vector<Color>(6, Color{1, 1, 1}), std::vector<float>(6, alpha));
        const TransferTable table([&](float x) { return tf(x); }, step);
        SCOPED_TRACE(testing::Message() << "alpha " << alpha << " step " << step << " shading " << toString(sh));
        EXPECT_TRUE(farmtest::premultipliedValid(farmtest::renderView(*vol, table, 20, 70, 40, s)));
      }
}

TEST(Invariants, NanAndInfVoxelsRenderToBackground) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  auto bad = farmtest::volumeOf(24, [&](int i, int j, int k) { return (i + j + k) % 3 == 0 ? nan : ((i + j + k) % 3 == 1 ? inf : -inf); });
  EXPECT_EQ(bad->nonFiniteVoxels(), uint64_t(24 * 24 * 24));
  EXPECT_EQ(bad->storedBricks(), 0u);
  auto empty = farmtest::volumeOf(24, [](int, int, int) { return 0.0f; });
  EXPECT_EQ(empty->storedBricks(), 0u);
  // A function that is transparent at the background value 0.
  const TransferTable tf = farmtest::constantTable({1, 0.5f, 0.2f}, 0.8f, 0.5, 0.01f);
  for (const auto* v : {bad.get(), empty.get()}) {
    RenderStats st;
    const PartialImage img = farmtest::renderView(*v, tf, 10, 45, 32, {}, &st);
    EXPECT_TRUE(farmtest::premultipliedValid(img));
    EXPECT_EQ(farmtest::meanAlpha(img), 0.0);
    EXPECT_EQ(st.samples, 0u) << "every brick is empty: all skipped";
  }
}

TEST(Invariants, DegenerateValueRangeDoesNotDivideByZero) {
  auto flat = farmtest::volumeOf(16, [](int, int, int) { return 3.0f; }, 3.0f, 3.0f);
  const TransferTable tf = farmtest::gaussianTable(6, 0.04f, 1.0f, 0.5);
  EXPECT_TRUE(farmtest::premultipliedValid(farmtest::renderView(*flat, tf, 0, 90, 24, {})));
}

// The raw float output (kind="image" format="raw") reads back bit for bit.
TEST(RawImageFile, RoundTripsEveryChannel) {
  PartialImage img = PartialImage::full(5, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x) img.at(x, y) = {0.1f * x, 0.2f * y, 0.05f, 0.3f + 0.1f * x};
  const std::string path = (farmtest::processScratchDir() / "raw_roundtrip.raw").string();
  writeRawRGBA(path, img);
  const PartialImage back = readRawRGBA(path);
  ASSERT_EQ(back.width(), 5);
  ASSERT_EQ(back.height(), 3);
  EXPECT_EQ(maxAbsDifference(img, back), 0.0f);
}
