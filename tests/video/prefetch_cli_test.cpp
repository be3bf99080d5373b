// Prefetch through farm-render, as a user runs a time-series video: on by
// default, the statistics say how much loading was hidden; --no-prefetch and
// <dataset prefetch="false"> turn it off and make the same frames; a memory
// budget that holds one step but not two turns it off with a log line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "../farm_render_run.h"
#include "farm/image/image.h"
#include "farm/video/video_probe.h"

namespace fs = std::filesystem;

namespace {

std::string job(const std::string& datasetExtra) {
  return R"(<job kind="video" name="prefetch-cli">
  <dataset source="gen:taylor-green" resolution="64" timesteps="5")" +
         datasetExtra + R"(/>
  <quality step="1"/>
  <video width="64" height="48" fps="8" duration="2" codec="h264" container="mkv"/>
  <keyframe azimuth="0" time="0"><range index="2" color="#f2c14e" alpha="0.6"/></keyframe>
  <keyframe azimuth="90" time="4"><range index="2" color="#f2c14e" alpha="0.6"/></keyframe>
</job>
)";
}

fs::path scratch(const std::string& name) { return farmtest::scratchFile("volfarm-prefetch-cli", name); }

constexpr int kFrames = 16;  // 2 s at 8 fps

// The decoded frames, one after the other (the files differ in Matroska's
// random segment id, so frames are compared, not bytes).
std::string framesOf(const fs::path& p) {
  std::string all;
  for (int i = 0; i < kFrames; ++i) {
    farm::ImageRGB8 img;
    if (!farm::decodeFrame(p.string(), i, img)) return "frame " + std::to_string(i) + " missing";
    all.append(img.rgb.begin(), img.rgb.end());
  }
  return all;
}

// "load hidden ... (N% of the load; L steps loaded, A ahead of time, U of those unused)"
struct LoadLine {
  int loaded = -1, ahead = -1, unused = -1;
};
LoadLine loadLine(const std::string& log) {
  std::smatch m;
  LoadLine l;
  if (std::regex_search(log, m, std::regex(R"((\d+) steps loaded, (\d+) ahead of time, (\d+) of those unused)")))
    l = {std::stoi(m[1]), std::stoi(m[2]), std::stoi(m[3])};
  return l;
}

farmtest::CliRun render(const std::string& jobText, const std::string& name, const std::string& args) {
  const fs::path j = scratch(name + ".xml"), out = scratch(name + ".mkv");
  std::ofstream(j) << jobText;
  fs::remove(out);
  return farmtest::runFarmRender(j.string() + " -o " + out.string() + " --threads 1 " + args);
}

}  // namespace

TEST(PrefetchCli, OnByDefaultOffByFlagOrAttributeAndTheVideosAreTheSame) {
  const farmtest::CliRun on = render(job(""), "on", "");
  ASSERT_EQ(on.exitCode, 0) << on.output;
  const LoadLine a = loadLine(on.output);
  EXPECT_EQ(a.loaded, 5) << on.output;
  EXPECT_EQ(a.ahead, 4) << on.output;
  EXPECT_EQ(a.unused, 0) << on.output;

  const farmtest::CliRun flag = render(job(""), "flag", "--no-prefetch");
  ASSERT_EQ(flag.exitCode, 0) << flag.output;
  EXPECT_EQ(loadLine(flag.output).ahead, 0) << flag.output;
  const farmtest::CliRun attr = render(job(R"( prefetch="false")"), "attr", "");
  ASSERT_EQ(attr.exitCode, 0) << attr.output;
  EXPECT_EQ(loadLine(attr.output).ahead, 0) << attr.output;

  const std::string video = framesOf(scratch("on.mkv"));
  ASSERT_EQ(video.size(), size_t(kFrames) * 64 * 48 * 3) << video;
  EXPECT_TRUE(video == framesOf(scratch("flag.mkv"))) << "prefetch changed the video";
  EXPECT_TRUE(video == framesOf(scratch("attr.mkv"))) << "prefetch changed the video";
}

TEST(PrefetchCli, ABudgetForOneStepButNotTwoTurnsItOffWithALogLine) {
  // A step of 64^3 is 512 bricks of 9^3 floats (1.5 MB); the job needs about
  // 1 MiB of volume and small image buffers: 2.5 MB holds one step, not two.
  const farmtest::CliRun tight = render(job(""), "tight", "--memory-per-rank 2500K");
  ASSERT_EQ(tight.exitCode, 0) << tight.output;
  EXPECT_NE(tight.output.find("prefetch off"), std::string::npos) << tight.output;
  EXPECT_EQ(loadLine(tight.output).ahead, 0) << tight.output;
  EXPECT_EQ(loadLine(tight.output).loaded, 5) << tight.output;
  const farmtest::CliRun roomy = render(job(""), "roomy", "--memory-per-rank 8M");
  ASSERT_EQ(roomy.exitCode, 0) << roomy.output;
  EXPECT_EQ(roomy.output.find("prefetch off"), std::string::npos) << roomy.output;
  EXPECT_EQ(loadLine(roomy.output).ahead, 4) << roomy.output;
  EXPECT_TRUE(framesOf(scratch("tight.mkv")) == framesOf(scratch("roomy.mkv")));
}
