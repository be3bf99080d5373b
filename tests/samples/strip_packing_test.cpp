// Opacity maps land in the channel and the pixels the manifest names.
#include <gtest/gtest.h>

#include "farm/image/image_io.h"
#include "farm/samples/manifest.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/samples/sample_layout.h"
#include "farm/samples/strip_packing.h"
#include "tests/scratch_dir.h"

namespace farm {
namespace {

// A distinct constant per (view, curve), so a misplaced map shows.
float mark(int view, int curve) { return float(10 + 40 * curve + 7 * view) / 255.0f; }

TEST(StripPacking, CurvesLandInTheirGroupAndChannelAndViewsInTheirRect) {
  const int curves = 4, views = 3, w = 5, h = 4;
  PackedStrips p(curves, views, w, h);
  for (int v = 0; v < views; ++v)
    for (int c = 0; c < curves; ++c) p.put(v, c, std::vector<float>(size_t(w * h), mark(v, c)));
  ASSERT_EQ(p.strips().size(), 2u);
  for (const ImageRGB8& s : p.strips()) {
    EXPECT_EQ(s.width, views * w);
    EXPECT_EQ(s.height, h);
  }
  SampleLayout l;
  l.width = w;
  l.height = h;
  for (int v = 0; v < views; ++v) {
    const Rect2i rect = l.viewRect(0, v);
    for (int y = rect.y0; y < rect.y1; ++y)
      for (int x = rect.x0; x < rect.x1; ++x) {
        for (int c = 0; c < curves; ++c) {
          const CurveChannel ch = channelOfCurve(c);
          EXPECT_EQ(p.strips()[size_t(ch.group)].rgb[(size_t(y) * views * w + x) * 3 + size_t(ch.channel)],
                    quantiseOpacity(mark(v, c)));
          EXPECT_NEAR(packedOpacity(p.strips(), c, x, y), mark(v, c), 0.5f / 255);
        }
        // Curve 3 is R of group 1; G and B of that group are unused and stay 0.
        EXPECT_EQ(p.strips()[1].rgb[(size_t(y) * views * w + x) * 3 + 1], 0);
        EXPECT_EQ(p.strips()[1].rgb[(size_t(y) * views * w + x) * 3 + 2], 0);
      }
  }
}

TEST(StripPacking, ChannelMappingIsTheOneTheManifestWrites) {
  EXPECT_EQ(channelOfCurve(0).group, 0);
  EXPECT_EQ(channelOfCurve(2).channel, 2);
  EXPECT_EQ(channelOfCurve(3).group, 1);
  EXPECT_EQ(channelOfCurve(3).channel, 0);
  EXPECT_EQ(channelOfCurve(5).channel, 2);
  JobSpec job;
  job.kind = JobKind::Samples;
  job.transfer.curves = 5;
  job.samples.zenithSteps = 1;
  job.samples.azimuthSteps = 2;
  const SampleLayout l = makeSampleLayout(job, 1);
  const SampleManifest m = parseManifestJson(manifestJson(makeSampleManifest(job, VolumeInfo{}, l)), "mem.json");
  ASSERT_EQ(m.centres.size(), 5u);
  EXPECT_FLOAT_EQ(m.centres[4], 5.0f / 6.0f);
  const std::string json = manifestJson(makeSampleManifest(job, VolumeInfo{}, l));
  EXPECT_NE(json.find("\"index\": 4,\n        \"centre\": 0.8333333,\n        \"group\": 1,\n        \"channel\": \"g\""),
            std::string::npos)
      << json;
}

TEST(StripPacking, RenderedMapsUseTheirAlphaAsGrey) {
  PartialImage img(4, 2, {1, 0, 3, 2});  // covers only part of the frame: the rest reads transparent
  img.at(1, 0) = {0.5f, 0.5f, 0.5f, 0.5f};
  img.at(2, 1) = {1, 1, 1, 1};
  PackedStrips p(1, 1, 4, 2);
  p.put(0, 0, img);
  EXPECT_EQ(p.strips()[0].rgb[(0 * 4 + 1) * 3], 128);
  EXPECT_EQ(p.strips()[0].rgb[(1 * 4 + 2) * 3], 255);
  EXPECT_EQ(p.strips()[0].rgb[(0 * 4 + 0) * 3], 0);
  EXPECT_THROW(p.put(0, 0, PartialImage::full(3, 2)), std::invalid_argument);
  EXPECT_THROW(p.put(1, 0, img), std::out_of_range);
}

TEST(StripPacking, AViewsMapsPutTogetherEqualEachPutAlone) {
  // Rects as a one-rank render leaves them: part of the frame, one empty; a
  // view put a second time keeps nothing of the first.
  const int curves = 4, w = 7, h = 5;
  const Rect2i rects[curves] = {{0, 0, 7, 5}, {2, 1, 6, 4}, {3, 3, 3, 3}, {6, 0, 7, 5}};
  std::vector<PartialImage> maps;
  for (int c = 0; c < curves; ++c) {
    PartialImage m(w, h, rects[c]);
    for (int y = rects[c].y0; y < rects[c].y1; ++y)
      for (int x = rects[c].x0; x < rects[c].x1; ++x) {
        const float a = float(1 + x + 7 * y + 50 * c) / 255.0f;
        m.at(x, y) = {a, a, a, a};
      }
    maps.push_back(std::move(m));
  }
  PackedStrips together(curves, 2, w, h), alone(curves, 2, w, h);
  for (int c = 0; c < curves; ++c) together.put(1, c, std::vector<float>(size_t(w * h), 1.0f));
  together.put(1, maps);
  for (int c = 0; c < curves; ++c) alone.put(1, c, maps[size_t(c)]);
  ASSERT_EQ(together.strips().size(), alone.strips().size());
  for (size_t g = 0; g < alone.strips().size(); ++g) EXPECT_EQ(together.strips()[g].rgb, alone.strips()[g].rgb);
  // Inside a rect its pixel, outside transparent.
  EXPECT_EQ(packedOpacity(together.strips(), 1, w + 2, 1), float(1 + 2 + 7 + 50) / 255.0f);
  EXPECT_EQ(packedOpacity(together.strips(), 1, w + 1, 1), 0.0f);
  EXPECT_EQ(packedOpacity(together.strips(), 2, w + 3, 3), 0.0f);
  maps.pop_back();
  EXPECT_THROW(together.put(0, maps), std::invalid_argument);
}

TEST(StripPacking, StripJpegsKeepChannelsApartAt444) {
  // Three different ramps in R, G, B: after JPEG each channel still holds its own.
  const int w = 64, h = 32;
  ImageRGB8 s = makeStrip(1, w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = &s.rgb[(size_t(y) * w + x) * 3];
      p[0] = uint8_t(x * 4);
      p[1] = uint8_t(y * 8);
      p[2] = uint8_t((x / 8 + y / 8) % 2 ? 200 : 20);
    }
  const std::string path = (farmtest::processScratchDir() / "packed_444.jpg").string();
  writeStripJpeg(path, s, 95);
  const ImageRGB8 d = decodeJpeg(path);
  double err = 0;
  for (size_t i = 0; i < s.rgb.size(); ++i) err += std::abs(int(s.rgb[i]) - int(d.rgb[i]));
  EXPECT_LT(err / double(s.rgb.size()), 2.0) << "mean abs error in 8-bit steps";
}

}  // namespace
}  // namespace farm
