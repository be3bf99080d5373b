#include "farm/video/video_encoder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "farm/image/image.h"
#include "farm/video/video_probe.h"

using namespace farm;
namespace fs = std::filesystem;

namespace {

constexpr int kWidth = 64, kHeight = 48, kFrames = 20;
constexpr double kFps = 10;

// Smooth colour waves that move with the frame index: frames half a period
// apart differ a lot, so a decoded frame can only match its own source.
ImageRGB8 gradientFrame(int index) {
  ImageRGB8 img{kWidth, kHeight, std::vector<uint8_t>(size_t(kWidth) * kHeight * 3)};
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      uint8_t* p = &img.rgb[(size_t(y) * kWidth + x) * 3];
      const double phase = double(index) / kFrames;
      p[0] = uint8_t(std::lround(128 + 100 * std::sin(2 * M_PI * (double(x) / kWidth + phase))));
      p[1] = uint8_t(std::lround(40 + 4 * y));
      p[2] = uint8_t(std::lround(128 + 100 * std::cos(2 * M_PI * (double(y) / kHeight - phase))));
    }
  return img;
}

double psnr(const ImageRGB8& a, const ImageRGB8& b) {
  double sum = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) sum += std::pow(double(a.rgb[i]) - double(b.rgb[i]), 2);
  const double mse = sum / double(a.rgb.size());
  return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99;
}

class VideoEncoderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("volfarm-video-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  bool folderHoldsOnly(std::initializer_list<std::string> names) const {
    size_t n = 0;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      ++n;
      if (std::find(names.begin(), names.end(), entry.path().filename().string()) == names.end()) return false;
    }
    return n == names.size();
  }
  fs::path dir_;
};

}  // namespace

TEST_F(VideoEncoderTest, WritesH264AndSubtitlesThatReadBack) {
  const std::string out = path("gradient.mkv");
  VideoEncoder encoder;
  encoder.open(out, kWidth, kHeight, kFps, 1000000);
  encoder.addSubtitle(0.0, 1.0, "First keyframe");
  encoder.addSubtitle(1.0, 2.0, "Vortex \xCF\x89 rises");  // UTF-8 omega
  for (int i = 0; i < kFrames; ++i) encoder.addFrame(gradientFrame(i));
  EXPECT_FALSE(fs::exists(out));  // nothing under the output name until finish()
  EXPECT_TRUE(fs::exists(encoder.temporaryPath()));
  encoder.finish();
  EXPECT_TRUE(folderHoldsOnly({"gradient.mkv"}));

  const VideoProbe probe = probeVideo(out);
  EXPECT_NE(probe.container.find("matroska"), std::string::npos);
  ASSERT_EQ(probe.count(ProbedStream::Kind::Video), 1);
  ASSERT_EQ(probe.count(ProbedStream::Kind::Subtitle), 1);
  const ProbedStream& video = *probe.first(ProbedStream::Kind::Video);
  EXPECT_EQ(video.codec, "h264");
  EXPECT_EQ(video.width, kWidth);
  EXPECT_EQ(video.height, kHeight);
  EXPECT_NEAR(video.fps, kFps, 1e-6);
  EXPECT_EQ(video.packets, kFrames);
  const ProbedStream& subs = *probe.first(ProbedStream::Kind::Subtitle);
  EXPECT_EQ(subs.codec, "subrip");
  ASSERT_EQ(subs.subtitles.size(), 2u);
  EXPECT_EQ(subs.subtitles[0].text, "First keyframe");
  EXPECT_NEAR(subs.subtitles[0].start, 0.0, 1e-3);
  EXPECT_NEAR(subs.subtitles[0].end, 1.0, 1e-3);
  EXPECT_EQ(subs.subtitles[1].text, "Vortex \xCF\x89 rises");
  EXPECT_NEAR(subs.subtitles[1].start, 1.0, 1e-3);
  EXPECT_NEAR(subs.subtitles[1].end, 2.0, 1e-3);
}

TEST_F(VideoEncoderTest, DecodedFrameMatchesItsSourceAbove30dB) {
  const std::string out = path("psnr.mkv");
  VideoEncoder encoder;
  encoder.open(out, kWidth, kHeight, kFps, 1000000);
  for (int i = 0; i < kFrames; ++i) encoder.addFrame(gradientFrame(i));
  encoder.finish();

  ImageRGB8 decoded;
  for (int index : {0, 7, kFrames - 1}) {
    ASSERT_TRUE(decodeFrame(out, index, decoded)) << index;
    ASSERT_EQ(decoded.width, kWidth);
    ASSERT_EQ(decoded.height, kHeight);
    // 30 dB: 4:2:0 chroma and a lossy codec, still a faithful frame.
    EXPECT_GT(psnr(decoded, gradientFrame(index)), 30.0) << index;
  }
  ASSERT_TRUE(decodeFrame(out, 7, decoded));
  EXPECT_LT(psnr(decoded, gradientFrame(17)), 20.0);  // half a period away: the frame order is right
  EXPECT_FALSE(decodeFrame(out, kFrames, decoded));
}

TEST_F(VideoEncoderTest, FractionalFpsAndLateSubtitles) {
  const std::string out = path("ntsc.mkv");
  VideoEncoder encoder;
  encoder.open(out, kWidth, kHeight, 29.97, 500000);
  for (int i = 0; i < 6; ++i) encoder.addFrame(gradientFrame(i).rgb.data());
  encoder.addSubtitle(0.0, 0.1, "added after the frames");  // allowed any time before finish()
  encoder.finish();
  const VideoProbe probe = probeVideo(out);
  const ProbedStream& video = *probe.first(ProbedStream::Kind::Video);
  EXPECT_NEAR(video.fps, 29.97, 1e-3);
  EXPECT_EQ(video.packets, 6);
  const ProbedStream* subs = probe.first(ProbedStream::Kind::Subtitle);
  ASSERT_NE(subs, nullptr);
  ASSERT_EQ(subs->subtitles.size(), 1u);
  EXPECT_EQ(subs->subtitles[0].text, "added after the frames");
}

TEST_F(VideoEncoderTest, WithoutSubtitlesThereIsNoSubtitleStream) {
  const std::string out = path("plain.mkv");
  VideoEncoder encoder;
  VideoEncoderOptions options;
  options.subtitles = false;
  options.preset = "ultrafast";
  encoder.open(out, kWidth, kHeight, kFps, 500000, options);
  EXPECT_THROW(encoder.addSubtitle(0, 1, "x"), std::logic_error);
  for (int i = 0; i < 3; ++i) encoder.addFrame(gradientFrame(i));
  encoder.finish();
  const VideoProbe probe = probeVideo(out);
  EXPECT_EQ(probe.count(ProbedStream::Kind::Subtitle), 0);
  EXPECT_EQ(probe.first(ProbedStream::Kind::Video)->packets, 3);
}

TEST_F(VideoEncoderTest, OddSizeIsRefusedWithAClearMessage) {
  VideoEncoder encoder;
  try {
    encoder.open(path("odd.mkv"), 641, 360, 25, 4000000);
    FAIL() << "an odd width was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "H.264 yuv420p needs even width and height, got 641x360");
  }
  EXPECT_THROW(encoder.open(path("odd.mkv"), 640, 361, 25, 4000000), std::invalid_argument);
  EXPECT_FALSE(encoder.isOpen());
  EXPECT_TRUE(folderHoldsOnly({}));
}

TEST_F(VideoEncoderTest, EncoderDestroyedWithoutFinishLeavesNoFile) {
  const std::string out = path("aborted.mkv");
  std::string temporary;
  try {
    VideoEncoder encoder;
    encoder.open(out, kWidth, kHeight, kFps, 500000);
    encoder.addSubtitle(0, 1, "never written");
    temporary = encoder.temporaryPath();
    EXPECT_EQ(temporary, partialVideoPath(out));
    EXPECT_EQ(fs::path(temporary).parent_path(), dir_);  // next to the output: the rename stays on one disk
    for (int i = 0; i < 5; ++i) encoder.addFrame(gradientFrame(i));
    EXPECT_TRUE(fs::exists(temporary));
    throw std::runtime_error("a render failed midway");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(temporary));
  EXPECT_TRUE(folderHoldsOnly({}));
}

TEST_F(VideoEncoderTest, FinishReplacesAnOlderFileAtomically) {
  const std::string out = path("again.mkv");
  for (int frames : {4, 2}) {
    VideoEncoder encoder;
    encoder.open(out, kWidth, kHeight, kFps, 500000);
    for (int i = 0; i < frames; ++i) encoder.addFrame(gradientFrame(i));
    if (frames == 2) {  // the old file stays whole while the new one is written
      EXPECT_EQ(probeVideo(out).first(ProbedStream::Kind::Video)->packets, 4);
    }
    encoder.finish();
  }
  EXPECT_EQ(probeVideo(out).first(ProbedStream::Kind::Video)->packets, 2);
  EXPECT_TRUE(folderHoldsOnly({"again.mkv"}));
}

TEST_F(VideoEncoderTest, MisuseIsRefused) {
  VideoEncoder encoder;
  EXPECT_THROW(encoder.addFrame(gradientFrame(0)), std::logic_error);
  EXPECT_THROW(encoder.finish(), std::logic_error);
  EXPECT_THROW(encoder.open(path("x.mkv"), 64, 48, 0, 1000), std::invalid_argument);
  EXPECT_THROW(encoder.open(path("missing-folder/x.mkv"), 64, 48, 10, 1000), std::runtime_error);
  encoder.open(path("x.mkv"), 64, 48, 10, 100000);
  EXPECT_THROW(encoder.addFrame(ImageRGB8{32, 48, std::vector<uint8_t>(32 * 48 * 3)}), std::invalid_argument);
  EXPECT_THROW(encoder.addSubtitle(2, 1, "backwards"), std::invalid_argument);
}
