// Spline paths over the north and the south pole (and close by), rendered
// frame by frame as the video job renders them, from asymmetric volumes (a
// made-up one and the ITK T1 head scan imported with farm-convert): the
// picture never jumps between two consecutive frames. (That a frame on a
// keyframe is the image job of it: keyframe_path_test, tests/video.)
//
// VOLFARM_POLE_FRAMES=DIR writes every rendered frame there as a PNG, to look at.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "../io/io_test_util.h"
#include "asymmetric_volume.h"
#include "farm/animation/keyframe_path.h"
#include "farm/image/image_io.h"
#include "farm/io/dataset_source.h"
#include "farm/io/vdb_file.h"
#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "farm/render/raycaster.h"

using namespace farm;

namespace {

const char* const kItkT1 = "/usr/share/doc/insighttoolkit5-examples/examples/Data/KmeansTest_T1UCharRaw.nii.gz";
const std::string kConvert = std::string(VOLFARM_BINARY_DIR) + "/tools/farm-convert";

using iotest::TempDir;

// A video job over `keyframes` (XML elements) on `dataset`, 25 fps.
JobSpec poleJob(const std::string& dataset, const std::string& transfer, const std::string& keyframes,
                double seconds, const std::string& baseDir) {
  const std::string xml = "<job kind=\"video\" name=\"pole\">" + dataset +
                          "<quality step=\"0.5\"/>" + transfer + "<video width=\"96\" height=\"96\" fps=\"25\" duration=\"" +
                          std::to_string(seconds) + "\"/>" + keyframes + "</job>";
  return parseJobString(xml, "pole.xml", baseDir);
}

ImageRGB8 renderFrame(const JobSpec& job, const BrickVolume& volume, const OrbitView& view,
                      const std::vector<RangeSpec>& ranges) {
  RenderStats stats;
  const Camera cam = makeCamera(view, volume.info(), job.video.width, job.video.height);
  return toRGB8(render({&volume}, cam, makeTransferTable(job, ranges), RenderSettings::fromJob(job), stats),
                job.video.background);
}

double meanAbsDifference(const ImageRGB8& a, const ImageRGB8& b) {
  double sum = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) sum += std::abs(int(a.rgb[i]) - int(b.rgb[i]));
  return sum / double(a.rgb.size());
}

std::string seriesText(const std::vector<double>& d) {
  std::string s;
  char buf[32];
  for (double v : d) {
    std::snprintf(buf, sizeof buf, "%.3f ", v);
    s += buf;
  }
  return s;
}

// Renders every frame of the job's timeline; returns the mean absolute
// difference (8-bit levels, over RGB) between each frame and the next. With
// VOLFARM_KEEP_TEST_FARM set (the tests' one override: keep what they made),
// the frames stay as PNGs in the temporary folder's volfarm-pole-frames/.
std::vector<double> frameDifferences(const JobSpec& job, const BrickVolume& volume, const std::string& tag) {
  const std::vector<FrameParams> frames = interpolateFrames(job);
  std::string dump;
  if (std::getenv("VOLFARM_KEEP_TEST_FARM")) {
    dump = (std::filesystem::temp_directory_path() / "volfarm-pole-frames").string();
    std::filesystem::create_directories(dump);
    std::printf("keeping the frames of %s in %s\n", tag.c_str(), dump.c_str());
  }
  std::vector<double> diffs;
  ImageRGB8 previous;
  for (size_t i = 0; i < frames.size(); ++i) {
    const ImageRGB8 img = renderFrame(job, volume, frames[i].view, frames[i].ranges);
    if (!dump.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "%s_%03zu.png", tag.c_str(), i);
      writePng((std::filesystem::path(dump) / name).string(), img);
    }
    if (i > 0) diffs.push_back(meanAbsDifference(previous, img));
    previous = img;
  }
  return diffs;
}

double median(std::vector<double> d) {
  std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
  return d[d.size() / 2];
}

// The largest ratio of a difference to the mean of its two neighbours, and
// of the largest difference to the median: the numbers the checks bound.
std::string summary(const std::vector<double>& d) {
  double worst = 0;
  size_t at = 0;
  for (size_t i = 1; i + 1 < d.size(); ++i) {
    const double r = d[i] / (0.5 * (d[i - 1] + d[i + 1]));
    if (r > worst) worst = r, at = i;
  }
  char buf[128];
  std::snprintf(buf, sizeof buf, "largest jump %.2f x its neighbours (frame %zu -> %zu), largest %.2f x the median",
                worst, at, at + 1, *std::max_element(d.begin(), d.end()) / median(d));
  return buf;
}

// No difference exceeds 1.5 times the mean of its two neighbours.
::testing::AssertionResult noJump(const std::vector<double>& d) {
  for (size_t i = 1; i + 1 < d.size(); ++i) {
    const double neighbours = 0.5 * (d[i - 1] + d[i + 1]);
    if (d[i] > 1.5 * neighbours)
      return ::testing::AssertionFailure() << "frame " << i << " -> " << i + 1 << ": difference " << d[i] << " is "
                                           << d[i] / neighbours << " x its neighbours' mean; series: " << seriesText(d);
  }
  return ::testing::AssertionSuccess() << seriesText(d);
}

// An even pace: no difference above twice the median (a spin burst as the
// upright frame whirls round close to a pole is no jump from one frame to the
// next, but it is one to the eye).
::testing::AssertionResult evenPace(const std::vector<double>& d) {
  const double most = *std::max_element(d.begin(), d.end()), middle = median(d);
  if (most > 2 * middle)
    return ::testing::AssertionFailure() << "largest difference " << most << " is " << most / middle << " x the median";
  return ::testing::AssertionSuccess();
}

const char* const kSyntheticTransfer = "<transfer curves=\"6\" sigma=\"0.08\"/>";
const char* const kT1Transfer = "<transfer curves=\"6\" sigma=\"0.04\"/>";
const char* const kT1Ranges =
    "<range index=\"1\" color=\"#c89070\" alpha=\"0.015\"/><range index=\"2\" color=\"#d8a070\" alpha=\"0.05\"/>"
    "<range index=\"3\" color=\"#f0d090\" alpha=\"0.5\"/><range index=\"4\" color=\"#fff4d0\" alpha=\"0.9\"/>";

std::string keyframe(float azimuth, float zenith, const std::string& easing, const std::string& ranges) {
  return "<keyframe azimuth=\"" + std::to_string(azimuth) + "\" zenith=\"" + std::to_string(zenith) +
         "\" interpolation=\"" + easing + "\">" + ranges + "</keyframe>";
}

// The path: (0, 40) -> (180, 10) over the north pole, and its mirror
// image (0, 140) -> (180, 170) under the south pole; 2 s at 25 fps.
std::string overThePole(bool north, const std::string& ranges) {
  return north ? keyframe(0, 40, "spline", ranges) + keyframe(180, 10, "spline", ranges)
               : keyframe(0, 140, "spline", ranges) + keyframe(180, 170, "spline", ranges);
}

// Renders the frames of a video job over `keys` on `dataset` (beside the
// job in `dir`); prints and returns the frame-to-frame differences.
std::vector<double> pathDifferences(const std::string& dataset, const std::string& transfer, const std::string& keys,
                                    double seconds, const TempDir& dir, const std::string& tag) {
  const JobSpec job = poleJob(dataset, transfer, keys, seconds, dir.path().string());
  const auto volume = makeVolumeSource(job.dataset)->loadAll(0);
  const std::vector<double> d = frameDifferences(job, *volume, tag);
  std::printf("%s: %s\n  %s\n", tag.c_str(), summary(d).c_str(), seriesText(d).c_str());
  return d;
}

const char* const kAsymmetric = "<dataset source=\"vdb\" path=\"asymmetric.vdb\"/>";
const char* const kAsymmetricRanges = "<range index=\"2\" alpha=\"0.3\"/><range index=\"4\" alpha=\"0.6\"/>";

}  // namespace

TEST(PolePathRender, AsymmetricVolumeNoJumpOverEitherPole) {
  TempDir dir;
  writeVdb(dir.file("asymmetric.vdb"), test::asymmetricVolume(), 0, "density");
  for (bool north : {true, false}) {
    const std::vector<double> d = pathDifferences(kAsymmetric, kSyntheticTransfer, overThePole(north, kAsymmetricRanges),
                                                  2, dir, north ? "synthetic_north" : "synthetic_south");
    ASSERT_EQ(d.size(), 49u);
    EXPECT_TRUE(noJump(d)) << (north ? "north" : "south");
  }
}

TEST(PolePathRender, T1HeadScanNoJumpOverEitherPole) {
  if (!std::filesystem::exists(kItkT1)) GTEST_SKIP() << "insighttoolkit5-examples not installed";
  TempDir dir;
  const std::string cmd = kConvert + " " + kItkT1 + " -o " + dir.file("t1.vdb") + " --grid t1 --log-level warn";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  for (bool north : {true, false}) {
    const std::vector<double> d = pathDifferences("<dataset source=\"vdb\" path=\"t1.vdb\" grid=\"t1\"/>", kT1Transfer,
                                                  overThePole(north, kT1Ranges), 2, dir, north ? "t1_north" : "t1_south");
    ASSERT_EQ(d.size(), 49u);
    EXPECT_TRUE(noJump(d)) << (north ? "north" : "south");
  }
}

// Paths that pass close to a pole, cross one between other keyframes, stop on
// one, or circle one: no jump on any of them either.
TEST(PolePathRender, NoJumpNearAcrossAndOnThePoles) {
  TempDir dir;
  writeVdb(dir.file("asymmetric.vdb"), test::asymmetricVolume(), 0, "density");
  auto k = [&](float a, float z) { return keyframe(a, z, "spline", kAsymmetricRanges); };
  struct Path {
    const char* name;
    std::string keys;
    double seconds;
    bool even;  // one kind of motion all along: an even pace is expected too
  };
  const std::vector<Path> paths = {
      {"pass_0.9deg", k(0, 10) + k(170, 10), 2, true},  // closest approach to the pole
      {"pass_3.6deg", k(0, 20) + k(160, 20), 2, true},
      {"pass_7deg", k(0, 20) + k(140, 20), 2, true},
      {"pass_16deg", k(0, 30) + k(120, 30), 2, true},
      {"south_pass_3.6deg", k(0, 160) + k(160, 160), 2, true},
      {"cross_between", k(0, 40) + k(180, 10) + k(180, 60) + k(270, 60), 4, false},
      {"stop_on_pole", k(0, 40) + k(200, 0) + k(20, 40), 3, true},
      {"circle_pole_15", k(0, 15) + k(90, 15) + k(180, 15) + k(270, 15) + k(360, 15), 4, true},
  };
  for (const Path& p : paths) {
    const std::vector<double> d = pathDifferences(kAsymmetric, kSyntheticTransfer, p.keys, p.seconds, dir, p.name);
    EXPECT_TRUE(noJump(d)) << p.name;
    if (p.even) {
      EXPECT_TRUE(evenPace(d)) << p.name;
    }
  }
}
