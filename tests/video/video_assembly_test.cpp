// Video segments and their assembly (farm/assembly/video_assembly.h):
// raw segments hold the H.264 encoder's own input and assemble into the bytes
// of one encoder fed the RGB frames, alone or beside lossless ones;
// lossless RGB H.264 segments give back their exact pixels (and an older
// build's FFV1 ones are read as theirs); a final encode of segments is
// the file one encoder writes from the same frames; H.264 segments joined
// without re-encoding keep the frame count, timing and cues; what does not add
// up is refused with nothing under the output name; an assembly that takes
// each segment as it comes writes the bytes of one that had them all.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "farm/accuracy/output_accuracy.h"

#include "farm/animation/keyframe_timeline.h"
#include "farm/assembly/job_video.h"
#include "farm/assembly/video_assembly.h"
#include "farm/image/image.h"
#include "farm/job/job_parser.h"
#include "farm/video/video_encoder.h"
#include "farm/video/raw_frame_reader.h"
#include "farm/video/video_probe.h"
#include "farm/video/video_reader.h"
#include "tests/video/matroska_bytes.h"

using namespace farm;
namespace fs = std::filesystem;

namespace {

const char* kJob = R"(<job kind="video" name="assembly">
  <dataset source="gen:taylor-green" resolution="16" timesteps="2"/>
  <video width="64" height="48" fps="12.5" duration="2" bitrate="800k"/>
  <keyframe azimuth="0" time="0"><annotation>first</annotation></keyframe>
  <keyframe azimuth="90" time="1"><annotation>second</annotation></keyframe>
</job>)";

ImageRGB8 frame(int index) {
  ImageRGB8 img{64, 48, std::vector<uint8_t>(64 * 48 * 3)};
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      uint8_t* p = &img.rgb[(size_t(y) * 64 + x) * 3];
      p[0] = uint8_t((x * 4 + index * 9) & 255);
      p[1] = uint8_t((y * 5 + index * 3) & 255);
      p[2] = uint8_t(std::lround(128 + 100 * std::sin(0.2 * (x + y) + 0.3 * index)));
    }
  return img;
}

std::vector<ImageRGB8> decodeAll(const std::string& path) {
  std::vector<ImageRGB8> out;
  VideoFrameReader r(path);
  ImageRGB8 f;
  while (r.next(f)) out.push_back(f);
  return out;
}

class VideoSegments : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("volfarm-assembly-" + std::to_string(::getpid()) + "-" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    ParseOptions o;
    o.checkFiles = false;
    job = parseJobString(kJob, "assembly.xml", "", o);
  }
  void TearDown() override { fs::remove_all(dir); }
  // Frames [a, b] as a segment of the given kind.
  std::string segment(int a, int b, VideoFileKind kind, const std::string& name) {
    const std::string p = (dir / name).string();
    VideoEncoder e;
    openJobVideo(e, job, p, kind);
    for (int i = a; i <= b; ++i) e.addFrame(frame(i));
    e.finish();
    return p;
  }
  // Frames [a, b] as a lossless segment whose estimate is `accuracy`, as farm-render writes one.
  std::string estimatedSegment(int a, int b, const OutputAccuracy& accuracy, const std::string& name) {
    const std::string p = (dir / name).string();
    VideoEncoder e;
    openJobVideo(e, job, p, VideoFileKind::LosslessSegment);
    for (int i = a; i <= b; ++i) e.addFrame(frame(i));
    e.setReservedTag(kAccuracyTag, accuracyTag(accuracy));
    e.finish();
    return p;
  }
  fs::path dir;
  JobSpec job;
};

std::string bytesOf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_F(VideoSegments, LosslessSegmentsGiveBackTheirPixels) {
  const std::string s = segment(0, 7, VideoFileKind::LosslessSegment, "s.mkv");
  const VideoProbe p = probeVideo(s);
  EXPECT_EQ(p.first(ProbedStream::Kind::Video)->codec, "h264");
  EXPECT_EQ(p.first(ProbedStream::Kind::Video)->pixelFormat, "gbrp") << "RGB, not yuv420p";
  EXPECT_EQ(p.count(ProbedStream::Kind::Subtitle), 0);
  const std::vector<ImageRGB8> back = decodeAll(s);
  ASSERT_EQ(back.size(), 8u);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(back[size_t(i)].rgb, frame(i).rgb) << i;
}

// What `ffmpeg` makes of a segment: `args` between its input and output (the old FFV1 segments' stand-in).
std::string recoded(const std::string& segment, const std::string& args, const std::string& name) {
  const std::string out = (fs::path(segment).parent_path() / name).string();
  const std::string cmd = "ffmpeg -nostdin -v error -y -i '" + segment + "' -map 0 -map_metadata 0 " + args + " '" + out + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return out;
}

// Builds before 2026-12-25 wrote lossless segments as FFV1 of BGR0; a job
// whose chunks ran across an upgrade has both kinds on disk. The final encode
// reads both as their pixels: the same video as from this build's segments.
// (The FFV1 segment is made here by the ffmpeg program from this build's, as
// the older build's encoder is gone: FFV1, BGR0, the segment's tags.)
TEST_F(VideoSegments, AnOlderBuildsFfv1SegmentsAssembleAsTheirPixels) {
  const std::vector<std::string> parts = {segment(0, 9, VideoFileKind::LosslessSegment, "a.mkv"),
                                          segment(10, 19, VideoFileKind::LosslessSegment, "b.mkv"),
                                          segment(20, 24, VideoFileKind::LosslessSegment, "c.mkv")};
  const std::string older = recoded(parts[1], "-c:v ffv1 -pix_fmt bgr0", "b-ffv1.mkv");
  const ProbedStream* v = probeVideo(older).first(ProbedStream::Kind::Video);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->codec, "ffv1");
  EXPECT_EQ(v->pixelFormat, "bgr0");
  const std::vector<ImageRGB8> back = decodeAll(older);
  ASSERT_EQ(back.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(back[size_t(i)].rgb, frame(10 + i).rgb) << "FFV1 frame " << i;

  const std::string mixed = (dir / "mixed.mkv").string(), current = (dir / "current.mkv").string();
  EXPECT_EQ(assembleVideo(job, {parts[0], older, parts[2]}, mixed, VideoAssembly::Encode).frames, 25);
  EXPECT_EQ(assembleVideo(job, parts, current, VideoAssembly::Encode).frames, 25);
  const std::vector<ImageRGB8> a = decodeAll(mixed), b = decodeAll(current);
  ASSERT_EQ(a.size(), 25u);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].rgb, b[i].rgb) << "frame " << i;
  EXPECT_EQ(probeVideo(mixed).tags, probeVideo(current).tags);

  // FFV1 of anything but RGB is no lossless segment of ours (its RGB would be
  // converted): refused, naming the segment and what it holds; nothing written.
  const std::string yuv = recoded(parts[1], "-c:v ffv1 -pix_fmt yuv420p", "b-ffv1-yuv.mkv");
  const std::string out = (dir / "out.mkv").string();
  const std::vector<std::string> h264 = {segment(0, 9, VideoFileKind::Segment, "ya.mkv"),
                                         segment(20, 24, VideoFileKind::Segment, "yc.mkv")};
  for (const VideoAssembly mode : {VideoAssembly::Encode, VideoAssembly::Concat}) {
    const bool encode = mode == VideoAssembly::Encode;
    const std::string bad = encode ? yuv : older;  // a concatenation copies H.264 packets alone
    try {
      assembleVideo(job, {encode ? parts[0] : h264[0], bad, encode ? parts[2] : h264[1]}, out, mode);
      ADD_FAILURE() << bad << " was assembled (" << toString(mode) << ")";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(bad + ": not a segment the " + toString(mode) + " assembly reads"), std::string::npos) << what;
      EXPECT_NE(what.find(encode ? "holds ffv1 yuv420p" : "holds ffv1 bgr0"), std::string::npos) << what;
    }
    EXPECT_FALSE(fs::exists(out));
  }
}

// A raw segment is the H.264 encoder's input itself: yuv420p after the
// encoder's own conversion, uncompressed (1.5 bytes a pixel). Its frames are
// what the ffmpeg program's swscale makes of the same RGB (bicubic, BT.601),
// and a final encode of raw segments, alone or mixed with lossless ones, is
// the file one encoder fed the RGB frames writes, byte for byte (but
// Matroska's random UIDs).
TEST_F(VideoSegments, RawSegmentsAssembleIntoTheBytesOfOneEncoder) {
  const int n = videoFrameCount(job.video);
  const std::string raw = segment(10, 19, VideoFileKind::RawSegment, "b-raw.mkv");
  const VideoProbe p = probeVideo(raw);
  const ProbedStream* v = p.first(ProbedStream::Kind::Video);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->codec, "rawvideo");
  EXPECT_EQ(v->pixelFormat, "yuv420p");
  EXPECT_EQ(v->packets, 10);
  EXPECT_EQ(p.count(ProbedStream::Kind::Subtitle), 0);
  const uintmax_t frameBytes = yuv420pBytes(64, 48);
  EXPECT_GE(fs::file_size(raw), 10 * frameBytes);
  EXPECT_LT(fs::file_size(raw), 10 * frameBytes + 4096) << "no compression, little container";

  // Frame 12 against the ffmpeg program's conversion of its RGB.
  RawFrameReader reader(raw);
  EXPECT_EQ(reader.width(), 64);
  EXPECT_EQ(reader.height(), 48);
  std::vector<uint8_t> packed;
  for (int i = 0; i <= 2; ++i) ASSERT_TRUE(reader.next(packed));
  {
    std::ofstream rgb(dir / "f12.rgb", std::ios::binary);
    const ImageRGB8 f = frame(12);
    rgb.write(reinterpret_cast<const char*>(f.rgb.data()), std::streamsize(f.rgb.size()));
  }
  const std::string cmd = "ffmpeg -nostdin -v error -y -f rawvideo -pix_fmt rgb24 -s 64x48 -i '" + (dir / "f12.rgb").string() +
                          "' -sws_flags bicubic -pix_fmt yuv420p -f rawvideo '" + (dir / "f12.yuv").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  EXPECT_TRUE(bytesOf((dir / "f12.yuv").string()) == std::string(packed.begin(), packed.end()))
      << "frame 12 is not swscale's yuv420p of its RGB";
  std::vector<uint8_t> rest;
  int more = 0;
  while (reader.next(rest)) ++more;
  EXPECT_EQ(more, 7);

  // The whole file from raw segments, and from raw and lossless ones, against one encoder's.
  const std::string whole = (dir / "whole.mkv").string();
  {
    VideoEncoder e;
    openJobVideo(e, job, whole, VideoFileKind::Whole);
    for (int i = 0; i < n; ++i) e.addFrame(frame(i));
    e.setReservedTag(kAccuracyTag, "none");  // as the assembly of segments without an estimate
    e.finish();
  }
  const std::vector<std::string> raws = {segment(0, 9, VideoFileKind::RawSegment, "a-raw.mkv"), raw,
                                         segment(20, 24, VideoFileKind::RawSegment, "c-raw.mkv")};
  const std::vector<std::string> mixed = {segment(0, 9, VideoFileKind::LosslessSegment, "a.mkv"), raw,
                                          segment(20, 24, VideoFileKind::LosslessSegment, "c.mkv")};
  for (const auto& parts : {raws, mixed}) {
    const std::string out = (dir / "out.mkv").string();
    fs::remove(out);
    EXPECT_EQ(assembleVideo(job, parts, out, VideoAssembly::Encode).frames, n);
    const std::string got = farmtest::withoutMatroskaUids(bytesOf(out)), want = farmtest::withoutMatroskaUids(bytesOf(whole));
    EXPECT_EQ(got.size(), want.size()) << parts[0];
    EXPECT_TRUE(got == want) << "the assembly of " << parts[0] << ", ... is not the single encoder's file";
  }
}

// A raw segment of another size, or raw pixels of another layout: refused,
// naming the segment, with nothing under the output name nor beside it.
TEST_F(VideoSegments, ARawSegmentOfAnotherSizeOrFormatIsRefused) {
  const std::string a = segment(0, 9, VideoFileKind::RawSegment, "a.mkv"), c = segment(20, 24, VideoFileKind::RawSegment, "c.mkv");
  const std::string b = segment(10, 19, VideoFileKind::RawSegment, "b.mkv");
  const std::string small = recoded(b, "-c:v rawvideo -pix_fmt yuv420p -vf scale=32:24", "b-small.mkv");
  const std::string yuv422 = recoded(b, "-c:v rawvideo -pix_fmt yuv422p", "b-422.mkv");
  ASSERT_EQ(probeVideo(small).first(ProbedStream::Kind::Video)->width, 32);
  ASSERT_EQ(probeVideo(small).first(ProbedStream::Kind::Video)->packets, 10);
  const std::string out = (dir / "out.mkv").string();
  const struct {
    std::string segment, says;
  } cases[] = {{small, ": its frames are 32x24, the job's 64x48"},
               {yuv422, ": not a segment the encode assembly reads (it holds rawvideo yuv422p"}};
  for (const auto& k : cases) {
    try {
      assembleVideo(job, {a, k.segment, c}, out, VideoAssembly::Encode);
      ADD_FAILURE() << k.segment << " was assembled";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(k.segment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(k.says), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(out));
    for (const auto& e : fs::directory_iterator(dir))
      EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
  }
}

TEST_F(VideoSegments, AFinalEncodeIsTheWholeFile) {
  const int n = videoFrameCount(job.video);  // 25
  ASSERT_EQ(n, 25);
  const std::string whole = segment(0, n - 1, VideoFileKind::Whole, "whole.mkv");
  const std::vector<std::string> parts = {segment(0, 9, VideoFileKind::LosslessSegment, "a.mkv"),
                                          segment(10, 19, VideoFileKind::LosslessSegment, "b.mkv"),
                                          segment(20, 24, VideoFileKind::LosslessSegment, "c.mkv")};
  const std::string out = (dir / "out.mkv").string();
  EXPECT_EQ(assembleVideo(job, parts, out, VideoAssembly::Encode).frames, n);
  const std::vector<ImageRGB8> a = decodeAll(out), b = decodeAll(whole);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].rgb, b[i].rgb) << i;
  const VideoProbe pa = probeVideo(out), pb = probeVideo(whole);
  ASSERT_EQ(pa.count(ProbedStream::Kind::Subtitle), 1);
  EXPECT_EQ(pa.first(ProbedStream::Kind::Subtitle)->subtitles.size(), 2u);
  EXPECT_NEAR(pa.durationSeconds, pb.durationSeconds, 1e-3);
}

TEST_F(VideoSegments, ConcatenationKeepsCountTimingAndCues) {
  const std::vector<std::string> parts = {segment(0, 11, VideoFileKind::Segment, "a.mkv"),
                                          segment(12, 24, VideoFileKind::Segment, "b.mkv")};
  const std::string out = (dir / "out.mkv").string(), whole = segment(0, 24, VideoFileKind::Whole, "whole.mkv");
  EXPECT_EQ(assembleVideo(job, parts, out, VideoAssembly::Concat).frames, 25);
  const VideoProbe p = probeVideo(out), w = probeVideo(whole);
  const ProbedStream& v = *p.first(ProbedStream::Kind::Video);
  EXPECT_EQ(v.codec, "h264");
  EXPECT_EQ(v.packets, 25);
  EXPECT_NEAR(v.fps, 12.5, 1e-6);
  EXPECT_NEAR(p.durationSeconds, w.durationSeconds, 1e-3);
  const auto& cues = p.first(ProbedStream::Kind::Subtitle)->subtitles;
  const auto& wholeCues = w.first(ProbedStream::Kind::Subtitle)->subtitles;
  ASSERT_EQ(cues.size(), wholeCues.size());
  for (size_t i = 0; i < cues.size(); ++i) {
    EXPECT_NEAR(cues[i].start, wholeCues[i].start, 1e-3);
    EXPECT_EQ(cues[i].text, wholeCues[i].text);
  }
  // The second segment's frames follow the first's in time and content.
  const std::vector<ImageRGB8> f = decodeAll(out);
  ASSERT_EQ(f.size(), 25u);
  auto close = [](const ImageRGB8& a, const ImageRGB8& b) {
    double sum = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) sum += std::abs(double(a.rgb[i]) - double(b.rgb[i]));
    return sum / double(a.rgb.size());
  };
  for (int i : {0, 11, 12, 24}) EXPECT_LT(close(f[size_t(i)], frame(i)), close(f[size_t(i)], frame((i + 6) % 25))) << i;
}

TEST_F(VideoSegments, SegmentsThatDoNotAddUpAreRefused) {
  const std::string out = (dir / "out.mkv").string();
  const std::vector<std::string> short_ = {segment(0, 9, VideoFileKind::LosslessSegment, "a.mkv")};
  try {
    assembleVideo(job, short_, out, VideoAssembly::Encode);
    ADD_FAILURE() << "assembled 10 of 25 frames";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("hold 10 frames, the job 25"), std::string::npos) << e.what();
  }
  const std::vector<std::string> h264 = {segment(0, 24, VideoFileKind::Segment, "h.mkv")};
  EXPECT_THROW(assembleVideo(job, h264, out, VideoAssembly::Encode), std::runtime_error);  // not lossless
  EXPECT_FALSE(fs::exists(out));
}

// farm-assemble --follow under the scheduler: segment i is read once it is
// there, while the later ones are still being rendered. The file is the one
// the assembly wrote when every segment was there at its start: one encoder,
// the frames in order, each segment's estimate in the header (written then at
// open) and the worst in the reserved tag, byte for byte (but the random
// UIDs every Matroska file gets).
TEST_F(VideoSegments, AnAssemblyThatTakesEachSegmentAsItComesWritesTheSameBytes) {
  ASSERT_TRUE(job.quality.estimate);
  const int n = videoFrameCount(job.video);
  const std::vector<std::pair<int, int>> ranges = {{0, 9}, {10, 19}, {20, 24}};
  fs::create_directories(dir / "rendering");
  std::vector<std::string> staged, parts;
  std::vector<OutputAccuracy> estimates;
  for (size_t i = 0; i < ranges.size(); ++i) {
    OutputAccuracy a;
    a.psnr = 44.5 - double(i);
    a.p999 = double(i + 1);
    a.outputs = ranges[i].second - ranges[i].first + 1;
    estimates.push_back(a);
    staged.push_back(estimatedSegment(ranges[i].first, ranges[i].second, a, "rendering/s" + std::to_string(i) + ".mkv"));
    parts.push_back((dir / ("s" + std::to_string(i) + ".mkv")).string());
  }
  // The assembly with every segment there at its start, spelt out: one encoder, its tags given at open.
  OutputAccuracy worst = estimates[0];
  worst.merge(estimates[1]);
  worst.merge(estimates[2]);
  const std::string chunks = "0-9: " + accuracyTag(estimates[0]) + " | 10-19: " + accuracyTag(estimates[1]) +
                             " | 20-24: " + accuracyTag(estimates[2]);
  const std::string expected = (dir / "expected.mkv").string();
  {
    VideoEncoder e;
    VideoEncoderOptions o;
    o.metadata = {{kAccuracyChunksTag, chunks}};
    openJobVideo(e, job, expected, VideoFileKind::Whole, o);
    for (int i = 0; i < n; ++i) e.addFrame(frame(i));  // what the lossless segments give back
    e.setReservedTag(kAccuracyTag, accuracyTag(worst));
    e.finish();
  }
  // Each segment comes into place only when the assembly asks for it.
  int encoded = 0;
  std::vector<int> encodedWhenAsked;
  const ProgressCallback progress = [&](const Progress& p) { encoded = p.done; };
  const SegmentWait wait = [&](size_t i, const std::string& path) {
    EXPECT_EQ(path, parts[i]);
    encodedWhenAsked.push_back(encoded);
    fs::rename(staged[i], parts[i]);
  };
  const std::string out = (dir / "out.mkv").string();
  EXPECT_EQ(assembleVideo(job, parts, out, VideoAssembly::Encode, progress, wait).frames, n);
  EXPECT_EQ(encodedWhenAsked, (std::vector<int>{0, 10, 20})) << "a segment's frames are encoded before the next one is asked for";
  // Byte for byte but the UIDs Matroska's muxer draws at random (two direct writes differ there too).
  const std::string got = farmtest::withoutMatroskaUids(bytesOf(out)), want = farmtest::withoutMatroskaUids(bytesOf(expected));
  EXPECT_NE(bytesOf(out), farmtest::withoutMatroskaUids(bytesOf(out))) << "the UIDs were found";
  EXPECT_EQ(got.size(), want.size());
  const size_t differ = size_t(std::mismatch(got.begin(), got.end(), want.begin(), want.end()).first - got.begin());
  EXPECT_TRUE(got == want) << "the assembly's file differs from the direct write's from byte " << differ << ": "
                           << got.substr(differ, 48) << " against " << want.substr(differ, 48);
  const VideoProbe p = probeVideo(out);
  std::map<std::string, std::string> tags(p.tags.begin(), p.tags.end());
  EXPECT_EQ(tags[kAccuracyChunksTag], chunks);
  EXPECT_EQ(parseAccuracyTag(tags[kAccuracyTag])->psnr, worst.psnr);
  EXPECT_EQ(p.first(ProbedStream::Kind::Subtitle)->subtitles.size(), 2u);
  // Nothing of the spool is left beside it.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
}

// A wait that gives up (farm-assemble --follow's time out) leaves nothing under the output name, nor beside it.
TEST_F(VideoSegments, AnAssemblyWhoseSegmentDoesNotComeLeavesNothing) {
  const std::vector<std::string> parts = {segment(0, 9, VideoFileKind::LosslessSegment, "a.mkv"),
                                          (dir / "b.mkv").string()};
  const std::string out = (dir / "out.mkv").string();
  const SegmentWait wait = [&](size_t i, const std::string& path) {
    if (!fs::exists(path)) throw std::runtime_error("segment " + std::to_string(i) + " did not come");
  };
  EXPECT_THROW(assembleVideo(job, parts, out, VideoAssembly::Encode, {}, wait), std::runtime_error);
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
}
