// A video job run as a user runs it, `mpirun -np 2 farm-render job.xml -o
// out.mkv`, frame-parallel (group size 1) and data-parallel (group size 2):
// the file read back holds one H.264 stream of the job's size, fps and frame
// count and one subtitle stream with the annotations, and its frames match the
// same frames rendered directly in this process.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "../animation/asymmetric_volume.h"
#include "farm/animation/keyframe_path.h"
#include "farm/animation/time_sample.h"
#include "farm/image/image.h"
#include "farm/image/image_io.h"
#include "farm/io/dataset_source.h"
#include "farm/io/vdb_file.h"
#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "farm/assembly/job_video.h"
#include "farm/video/video_probe.h"
#include "farm/video/video_reader.h"

using namespace farm;
namespace fs = std::filesystem;

namespace {

constexpr int kWidth = 96, kHeight = 64, kFrames = 12;  // 1.2 s at 10 fps
// Measured on frames 0, 5 and 11, both group sizes: RGB 31.4-36.7 dB, luma
// 48.0-49.3 dB. RGB is bounded by yuv420p itself: lossless x264 (-qp 0) of the
// same frame 0 gives 31.4 dB too (halved chroma on small saturated edges).
// Luma keeps full resolution, so it measures the encoder and the farm.
constexpr double kMinPsnr = 28, kMinLumaPsnr = 42;
const char* kFirstText = "Vortex tubes at t = 0";
const char* kSecondText = "Décroissance: later steps";  // UTF-8 survives the round trip

const char* kJob = R"(<?xml version="1.0" encoding="UTF-8"?>
<job kind="video" name="mpi-video-test">
  <dataset source="gen:taylor-green" resolution="32" timesteps="3"/>
  <quality step="0.75"/>
  <effects time-blend="true"/>
  <transfer curves="6" sigma="0.05"/>
  <video width="96" height="64" fps="10" duration="1.2" bitrate="2M" codec="h264" container="mkv"/>
  <keyframe azimuth="20" zenith="70" zoom="1.1" time="0">
    <range index="2" color="#2a6fdb" alpha="0.3"/>
    <range index="4" color="#f2c14e" alpha="0.8"/>
    <annotation>Vortex tubes at t = 0</annotation>
  </keyframe>
  <keyframe azimuth="120" zenith="50" zoom="1.3" time="2">
    <range index="1" color="#76b041" alpha="0.3"/>
    <range index="3" color="#e4572e" alpha="0.9"/>
    <annotation>Décroissance: later steps</annotation>
  </keyframe>
</job>
)";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("volfarm-video-mpi-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

struct CliRun {
  int exitCode;
  std::string log;
};

// mpirun -np 2 farm-render; one thread per rank, as the machine has 2 cores.
CliRun farmRender(const fs::path& job, const fs::path& out, int groupSize, int ranks = 2) {
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  setenv("OMPI_MCA_rmaps_base_oversubscribe", "1", 1);
  const std::string cmd = std::string(MPIEXEC) + " -np " + std::to_string(ranks) + " " + VOLFARM_BINARY_DIR "/worker/farm-render " +
                          job.string() + " -o " + out.string() + " --threads 1 --log-level info --group-size " +
                          std::to_string(groupSize) + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string log;
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) log += buf;
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128, log};
}

// Frame `index` of the job rendered on one process from the whole volume
// (with `roll` instead of the frame's own when given).
ImageRGB8 renderDirectly(const JobSpec& job, int index, std::optional<float> roll = std::nullopt) {
  FrameParams fp = interpolateFrames(job).at(size_t(index));
  if (roll) fp.view.roll = *roll;
  const auto source = makeVolumeSource(job.dataset);
  const TimeSample ts = sampleTime(fp.time, source->timesteps(), job.effects.timeBlend);
  const auto a = source->loadAll(ts.step0);
  std::shared_ptr<const BrickVolume> b;
  FrameVolume fv;
  fv.a = a.get();
  if (ts.step1 != ts.step0 && ts.weight > 0) {
    b = source->loadAll(ts.step1);
    fv.b = b.get();
    fv.blend = ts.weight;
  }
  RenderStats stats;
  const PartialImage img = render(fv, makeCamera(fp.view, source->info(), kWidth, kHeight),
                                  makeTransferTable(job, fp.ranges), RenderSettings::fromJob(job), stats);
  return toRGB8(img, job.video.background);
}

double psnrOf(double squaredErrors, size_t count) {
  const double mse = squaredErrors / double(count);
  return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99;
}

double psnr(const ImageRGB8& a, const ImageRGB8& b) {
  double sum = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) sum += std::pow(double(a.rgb[i]) - double(b.rgb[i]), 2);
  return psnrOf(sum, a.rgb.size());
}

// PSNR of the BT.601 luma alone: H.264 keeps luma at full resolution, so this
// measures the encoder and the farm, without yuv420p's halved chroma.
double lumaPsnr(const ImageRGB8& a, const ImageRGB8& b) {
  auto luma = [](const uint8_t* p) { return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]; };
  double sum = 0;
  for (size_t i = 0; i < a.rgb.size(); i += 3) sum += std::pow(luma(&a.rgb[i]) - luma(&b.rgb[i]), 2);
  return psnrOf(sum, a.rgb.size() / 3);
}

bool holdsText(const ProbedStream& s, const std::string& text) {
  for (const ProbedSubtitle& cue : s.subtitles)
    if (cue.text.find(text) != std::string::npos) return true;
  return false;
}

class VideoJobMpi : public ::testing::TestWithParam<int> {};

}  // namespace

TEST_P(VideoJobMpi, FileHoldsTheStreamsAndFramesMatchADirectRender) {
  const int groupSize = GetParam();
  const fs::path jobPath = scratch("job.xml"), out = scratch("out-g" + std::to_string(groupSize) + ".mkv");
  std::ofstream(jobPath) << kJob;
  fs::remove(out);
  const CliRun r = farmRender(jobPath, out, groupSize);
  ASSERT_EQ(r.exitCode, 0) << r.log;
  ASSERT_TRUE(fs::exists(out)) << r.log;
  // Data-parallel: one group of both ranks; frame-parallel: two groups sharing the frames.
  EXPECT_EQ(r.log.find("group 1 rendered") != std::string::npos, groupSize == 1) << r.log;

  const VideoProbe probe = probeVideo(out.string());
  EXPECT_NE(probe.container.find("matroska"), std::string::npos) << probe.container;
  ASSERT_EQ(probe.count(ProbedStream::Kind::Video), 1);
  const ProbedStream& video = *probe.first(ProbedStream::Kind::Video);
  EXPECT_EQ(video.codec, "h264");
  EXPECT_EQ(video.width, kWidth);
  EXPECT_EQ(video.height, kHeight);
  EXPECT_NEAR(video.fps, 10, 1e-3);
  EXPECT_EQ(video.packets, kFrames);
  ASSERT_EQ(probe.count(ProbedStream::Kind::Subtitle), 1);
  const ProbedStream& subs = *probe.first(ProbedStream::Kind::Subtitle);
  EXPECT_EQ(subs.subtitles.size(), 2u);
  EXPECT_TRUE(holdsText(subs, kFirstText));
  EXPECT_TRUE(holdsText(subs, kSecondText));

  const JobSpec job = parseJobFile(jobPath.string());
  // First, a blended middle frame, and the last; frames of either group.
  for (int index : {0, 5, kFrames - 1}) {
    ImageRGB8 decoded;
    ASSERT_TRUE(decodeFrame(out.string(), index, decoded)) << index;
    ASSERT_EQ(decoded.width, kWidth);
    ASSERT_EQ(decoded.height, kHeight);
    const ImageRGB8 direct = renderDirectly(job, index);
    const double own = psnr(decoded, direct), ownLuma = lumaPsnr(decoded, direct);
    // Another frame's render must match clearly worse: the frames are in order, not just similar.
    const double other = psnr(decoded, renderDirectly(job, index == 0 ? kFrames - 1 : 0));
    std::printf("group size %d, frame %2d: PSNR %.1f dB, luma %.1f dB (against frame %d: %.1f dB)\n", groupSize,
                index, own, ownLuma, index == 0 ? kFrames - 1 : 0, other);
    EXPECT_GT(own, kMinPsnr) << "frame " << index;
    EXPECT_GT(ownLuma, kMinLumaPsnr) << "frame " << index;
    EXPECT_GT(own, other + 10) << "frame " << index;
  }
  fs::remove(out);
}

INSTANTIATE_TEST_SUITE_P(GroupSizes, VideoJobMpi, ::testing::Values(1, 2),
                         [](const auto& info) { return "g" + std::to_string(info.param); });

// A spline path straight over the north pole on a volume without symmetry,
// frame-parallel on 2 ranks: every frame of the file, rolled ones included,
// is the direct render of its view; and an image job naming a frame's view
// (its roll included) renders that frame pixel for pixel, keyframes and a
// frame beside the pole alike: video ranks and image jobs build one camera.
TEST(VideoJobMpiPole, RolledFramesAreTheirViewsAndImageJobsOfThemMatchExactly) {
  writeVdb(scratch("asymmetric.vdb").string(), farm::test::asymmetricVolume(), 0, "density");
  const char* ranges = R"(<range index="2" color="#2a6fdb" alpha="0.3"/><range index="4" color="#f2c14e" alpha="0.8"/>)";
  auto jobText = [&](const std::string& kind, const std::string& output, const std::string& keyframes) {
    return "<job kind=\"" + kind + "\"><dataset source=\"vdb\" path=\"asymmetric.vdb\"/><quality step=\"0.75\"/>" +
           "<transfer curves=\"6\" sigma=\"0.08\"/>" + output + keyframes + "</job>";
  };
  const fs::path jobPath = scratch("pole.xml"), out = scratch("pole.mkv");
  std::ofstream(jobPath) << jobText("video", "<video width=\"96\" height=\"64\" fps=\"10\" duration=\"1.2\"/>",
                                    std::string("<keyframe azimuth=\"0\" zenith=\"40\" interpolation=\"spline\">") + ranges +
                                        "</keyframe><keyframe azimuth=\"180\" zenith=\"10\">" + ranges + "</keyframe>");
  fs::remove(out);
  const CliRun r = farmRender(jobPath, out, 1);
  ASSERT_EQ(r.exitCode, 0) << r.log;
  const JobSpec job = parseJobFile(jobPath.string());
  const std::vector<FrameParams> frames = interpolateFrames(job);
  ASSERT_EQ(int(frames.size()), kFrames);
  // The most rolled frame: beside the pole, where the upright picture would be upside down.
  int rolled = 0;
  for (int i = 0; i < kFrames; ++i)
    if (std::abs(frames[size_t(i)].view.roll) > std::abs(frames[size_t(rolled)].view.roll)) rolled = i;
  ASSERT_GT(std::abs(frames[size_t(rolled)].view.roll), 90) << rolled;

  for (int index : {0, rolled, kFrames - 1}) {
    SCOPED_TRACE(testing::Message() << "frame " << index);
    ImageRGB8 decoded;
    ASSERT_TRUE(decodeFrame(out.string(), index, decoded));
    const ImageRGB8 direct = renderDirectly(job, index);
    const double own = psnr(decoded, direct);
    EXPECT_GT(own, kMinPsnr);
    EXPECT_GT(lumaPsnr(decoded, direct), kMinLumaPsnr);
    if (index == rolled) {
      const double upright = psnr(decoded, renderDirectly(job, index, 0.0f));
      std::printf("pole frame %d (roll %.1f): PSNR %.1f dB, against its upright view %.1f dB\n", index,
                  frames[size_t(index)].view.roll, own, upright);
      EXPECT_GT(own, upright + 10) << "the file's frame is rolled as its view says";
    }
    // The frame's view as an image job's keyframe, on one rank like the direct render.
    const OrbitView& v = frames[size_t(index)].view;
    char keyframe[256];
    std::snprintf(keyframe, sizeof keyframe, "<keyframe azimuth=\"%.9g\" zenith=\"%.9g\" zoom=\"%.9g\" roll=\"%.9g\">",
                  v.azimuth, v.zenith, v.zoom, v.roll);
    const fs::path imageJob = scratch("pole-image.xml"), png = scratch("pole-image.png");
    std::ofstream(imageJob) << jobText("image", "<image width=\"96\" height=\"64\"/>", keyframe + std::string(ranges) + "</keyframe>");
    fs::remove(png);
    const CliRun ri = farmRender(imageJob, png, 0, 1);
    ASSERT_EQ(ri.exitCode, 0) << ri.log;
    const ImageRGB8 image = readPng(png.string());
    ASSERT_EQ(image.rgb.size(), direct.rgb.size());
    EXPECT_TRUE(image.rgb == direct.rgb) << "the image job of the frame's view is that frame";
  }
  fs::remove(out);
}

// A task's first frame in groups of one rank is cut into stripes across all
// of its ranks (worker/groups/frame_stripes.h): every decoded frame of the
// video, and the estimate in its tags, are the one-rank run's, at 2 and 3
// ranks as at 1 (where nothing is striped). H.264 predicts later frames from
// the first, so a first frame off by one level anywhere changes them all.
TEST(VideoJobMpiStripes, TheStripedFirstFrameKeepsTheOneRankVideoAtEveryRankCount) {
  const fs::path jobPath = scratch("stripes.xml");
  std::ofstream(jobPath) << kJob;
  std::vector<ImageRGB8> oneRank;
  std::string oneRankTag;
  for (const int ranks : {1, 2, 3}) {
    SCOPED_TRACE(testing::Message() << ranks << " ranks");
    const fs::path out = scratch("stripes-np" + std::to_string(ranks) + ".mkv");
    fs::remove(out);
    const CliRun r = farmRender(jobPath, out, 1, ranks);
    ASSERT_EQ(r.exitCode, 0) << r.log;
    const std::string striped = "frame 0 rendered in stripes by all " + std::to_string(ranks) + " ranks";
    EXPECT_EQ(r.log.find(striped) != std::string::npos, ranks > 1) << r.log;
    std::vector<ImageRGB8> frames;
    VideoFrameReader reader(out.string());
    for (ImageRGB8 f; reader.next(f);) frames.push_back(f);
    ASSERT_EQ(int(frames.size()), kFrames);
    std::string tag;
    for (const auto& [key, value] : probeVideo(out.string()).tags)
      if (key == kAccuracyTag) tag = value;
    EXPECT_FALSE(tag.empty()) << "the job's estimate is in the file";
    if (ranks == 1) {
      oneRank = frames, oneRankTag = tag;
      continue;
    }
    for (int i = 0; i < kFrames; ++i) EXPECT_TRUE(frames[size_t(i)].rgb == oneRank[size_t(i)].rgb) << "frame " << i;
    EXPECT_EQ(tag, oneRankTag);
  }
}
