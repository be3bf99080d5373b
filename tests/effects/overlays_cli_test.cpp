// Overlays end to end through farm-render: an image job with overlays is the
// same job without them with the overlays painted on, the statistics count
// the pixels, and a video carries the time label in its frames.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>

#include "farm/image/image.h"
#include "farm/image/image_io.h"
#include "farm/job/job_parser.h"
#include "farm/overlay/job_overlays.h"
#include "farm/video/video_probe.h"
#include "farm/volume/generators.h"
#include "tests/farm_render_run.h"

using namespace farm;
namespace fs = std::filesystem;

namespace {

using farmtest::CliRun;
CliRun farmRender(const std::string& args) { return farmtest::runFarmRender(args + " --threads 2"); }
fs::path scratch(const std::string& name) { return farmtest::scratchFile("volfarm_overlay_cli_test", name); }
uint64_t counter(const std::string& out, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex(name + R"(\s+(\d+))"))) return ~0ull;
  return std::stoull(m[1]);
}

const char* kOverlays = R"(<overlays><title>Shells</title><time-label format="step {step}"/><legend/></overlays>)";

std::string imageJob(const std::string& overlays) {
  return R"(<job kind="image" name="shells"><dataset source="gen:sphere-shells" resolution="32"/>
    <image width="320" height="240"/>)" + overlays + R"(<keyframe azimuth="30" zenith="60"/></job>)";
}

}  // namespace

TEST(OverlaysCli, AnImageJobIsThePlainImageWithTheOverlaysPainted) {
  const fs::path plainJob = scratch("plain.xml"), overJob = scratch("over.xml");
  std::ofstream(plainJob) << imageJob("");
  std::ofstream(overJob) << imageJob(kOverlays);
  const fs::path plainOut = scratch("plain.raw"), overOut = scratch("over.raw");
  const CliRun a = farmRender(plainJob.string() + " -o " + plainOut.string());
  const CliRun b = farmRender(overJob.string() + " -o " + overOut.string());
  ASSERT_EQ(a.exitCode, 0) << a.output;
  ASSERT_EQ(b.exitCode, 0) << b.output;
  EXPECT_EQ(counter(a.output, "overlay pixels"), 0u);
  const uint64_t painted = counter(b.output, "overlay pixels");
  EXPECT_GT(painted, 1000u);
  EXPECT_LT(painted, 320u * 240 / 3);
  // The same painter on the plain frame gives farm-render's frame, bit for bit.
  const JobSpec job = parseJobFile(overJob.string());
  PartialImage expected = readRawRGBA(plainOut.string());
  JobOverlays overlays(job, makeGenerator(job.dataset)->info());
  EXPECT_EQ(overlays.paint(expected, 0, 0, job.keyframes[0].ranges), painted);
  EXPECT_EQ(maxAbsDifference(expected, readRawRGBA(overOut.string())), 0.0f);
  // And the PNG a user looks at.
  const fs::path png = fs::path(VOLFARM_BINARY_DIR) / "tests" / "effects" / "overlays" / "shells_320x240.png";
  fs::create_directories(png.parent_path());
  EXPECT_EQ(farmRender(overJob.string() + " -o " + png.string()).exitCode, 0);
}

TEST(OverlaysCli, AVideoCarriesTheTimeLabelInItsFrames) {
  const std::string head = R"(<job kind="video" name="tg"><dataset source="gen:taylor-green" resolution="24" timesteps="3"/>
    <video width="320" height="240" fps="2" duration="1.5"/>)";
  const std::string tail = R"(<keyframe time="0"/><keyframe time="2"/></job>)";
  const fs::path plainJob = scratch("v-plain.xml"), overJob = scratch("v-over.xml");
  std::ofstream(plainJob) << head + tail;
  std::ofstream(overJob) << head + R"(<overlays><time-label format="t = {time:.1f}" size="0.08"/></overlays>)" + tail;
  const fs::path plainOut = scratch("plain.mkv"), overOut = scratch("over.mkv");
  const CliRun a = farmRender(plainJob.string() + " -o " + plainOut.string());
  const CliRun b = farmRender(overJob.string() + " -o " + overOut.string());
  ASSERT_EQ(a.exitCode, 0) << a.output;
  ASSERT_EQ(b.exitCode, 0) << b.output;
  EXPECT_GT(counter(b.output, "overlay pixels"), 3 * 300u);
  EXPECT_EQ(probeVideo(overOut.string()).first(ProbedStream::Kind::Video)->packets, 3);
  for (int frame = 0; frame < 3; ++frame) {
    ImageRGB8 p, o;
    ASSERT_TRUE(decodeFrame(plainOut.string(), frame, p));
    ASSERT_TRUE(decodeFrame(overOut.string(), frame, o));
    // The label sits in the upper left corner: the frames differ there, hardly elsewhere.
    double inCorner = 0, elsewhere = 0;
    int nc = 0, ne = 0;
    for (int y = 0; y < 240; ++y)
      for (int x = 0; x < 320; ++x)
        for (int c = 0; c < 3; ++c) {
          const double d = std::abs(int(p.rgb[(size_t(y) * 320 + x) * 3 + c]) - int(o.rgb[(size_t(y) * 320 + x) * 3 + c]));
          if (x < 160 && y < 40) inCorner += d, ++nc;
          else if (y > 64) elsewhere += d, ++ne;
        }
    EXPECT_GT(inCorner / nc, 3.0) << "frame " << frame;
    EXPECT_LT(elsewhere / ne, 1.0) << "frame " << frame;
    EXPECT_GT(inCorner / nc, 10 * elsewhere / ne) << "frame " << frame;
  }
}

TEST(OverlaysCli, BadSceneInputIsRefusedBeforeAnythingIsWritten) {
  const fs::path job = scratch("bad.xml"), out = scratch("bad.png");
  fs::remove(out);
  std::ofstream(job) << R"(<job kind="image"><dataset source="gen:marschner-lobb" resolution="16"/>
    <scene><isosurface value="7"/></scene><image width="32" height="32"/><keyframe/></job>)";
  const CliRun r = farmRender(job.string() + " -o " + out.string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find(":2: isosurface value=\"7\" is outside the dataset's value range [0, 1]"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}
