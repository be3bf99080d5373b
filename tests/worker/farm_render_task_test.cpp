// farm-render's options for one task of a job, as farm-scheduler passes them
// (and a user may): a segment of a video's timeline, some time steps of a
// samples job, a data root; what they refuse, with nothing written; and
// farm-assemble putting the pieces together as the whole run.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "farm/image/image.h"
#include "farm/samples/manifest.h"
#include "farm/video/video_probe.h"
#include "farm/video/video_reader.h"
#include "tests/scheduler/farm_harness.h"
#include "tests/scheduler/front_door_jobs.h"
#include "tests/scheduler/reference_run.h"

using namespace farmtest;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("volfarm-task-cli-" + std::to_string(getpid()));
  fs::create_directories(d);
  return d / name;
}

Outcome farmRender(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {program("worker/farm-render")};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.insert(argv.end(), {"--threads", "1", "--log-level", "warn"});
  return run(argv);
}

std::vector<farm::ImageRGB8> frames(const fs::path& video) { return decodedFrames(video); }

}  // namespace

TEST(FarmRenderTask, SegmentsAssembleIntoTheWholeRun) {
  const fs::path job = scratch("tour.xml");
  writeFile(job, smallVideo(2));  // 20 frames
  ASSERT_EQ(farmRender({job.string(), "-o", scratch("whole.mkv").string()}).exitCode, 0);
  for (const char* range : {"0-6", "7-13", "14-19"}) {
    const Outcome r = farmRender({job.string(), "-o", scratch(std::string("seg-") + range + ".mkv").string(), "--frames",
                                  range, "--segment", "lossless"});
    ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  }
  const farm::VideoProbe seg = farm::probeVideo(scratch("seg-7-13.mkv").string());
  EXPECT_EQ(seg.first(farm::ProbedStream::Kind::Video)->packets, 7);
  EXPECT_EQ(seg.count(farm::ProbedStream::Kind::Subtitle), 0) << "a segment has no subtitles";
  const Outcome a = run({program("tools/farm-assemble"), "video", job.string(), "-o", scratch("joined.mkv").string(),
                         scratch("seg-0-6.mkv").string(), scratch("seg-7-13.mkv").string(),
                         scratch("seg-14-19.mkv").string()});
  ASSERT_EQ(a.exitCode, 0) << a.err;
  const auto joined = frames(scratch("joined.mkv")), whole = frames(scratch("whole.mkv"));
  ASSERT_EQ(joined.size(), 20u);
  ASSERT_EQ(joined.size(), whole.size());
  for (size_t i = 0; i < joined.size(); ++i) EXPECT_EQ(joined[i].rgb, whole[i].rgb) << "frame " << i;
  // Out of order: refused, nothing written.
  const Outcome wrong = run({program("tools/farm-assemble"), "video", job.string(), "-o", scratch("wrong.mkv").string(),
                             scratch("seg-0-6.mkv").string(), scratch("seg-14-19.mkv").string()});
  EXPECT_EQ(wrong.exitCode, 2);
  EXPECT_NE(wrong.err.find("13 frames, the job 20"), std::string::npos) << wrong.err;
  EXPECT_FALSE(fs::exists(scratch("wrong.mkv")));
}

TEST(FarmRenderTask, TimeStepPartsMergeIntoTheWholeSet) {
  const fs::path job = scratch("samples.xml");
  writeFile(job, smallSamples());  // time steps 0-3
  ASSERT_EQ(farmRender({job.string(), "-o", scratch("whole").string()}).exitCode, 0);
  ASSERT_EQ(farmRender({job.string(), "-o", scratch("part-a").string(), "--timesteps", "0-1"}).exitCode, 0);
  ASSERT_EQ(farmRender({job.string(), "-o", scratch("part-b").string(), "--timesteps", "2-3"}).exitCode, 0);
  EXPECT_EQ(farm::readManifest(scratch("part-b").string()).timesteps, (std::vector<int>{2, 3}));
  const Outcome m = run({program("tools/farm-assemble"), "samples", "-o", scratch("merged").string(),
                         scratch("part-b").string(), scratch("part-a").string()});
  ASSERT_EQ(m.exitCode, 0) << m.err;
  for (const auto& e : fs::directory_iterator(scratch("whole")))
    EXPECT_EQ(readFile(scratch("merged") / e.path().filename()), readFile(e.path())) << e.path().filename();
  const Outcome twice = run({program("tools/farm-assemble"), "samples", "-o", scratch("twice").string(),
                             scratch("part-a").string(), scratch("part-a").string()});
  EXPECT_EQ(twice.exitCode, 2);
  EXPECT_NE(twice.err.find("time step 0 is in"), std::string::npos) << twice.err;
  EXPECT_FALSE(fs::exists(scratch("twice")));
}

TEST(FarmRenderTask, RangesOutsideTheJobAreRefusedBeforeRendering) {
  const fs::path video = scratch("range-video.xml"), samples = scratch("range-samples.xml");
  writeFile(video, smallVideo(2));
  writeFile(samples, smallSamples());
  const struct {
    std::vector<std::string> args;
    std::string says;
  } cases[] = {
      {{video.string(), "-o", scratch("x.mkv").string(), "--frames", "15-25"}, "the video has frames 0-19"},
      {{video.string(), "-o", scratch("x.mkv").string(), "--frames", "9-3"}, "ends before it starts"},
      {{video.string(), "-o", scratch("x.mkv").string(), "--frames", "0-3", "--segment", "ffv1"}, "expected h264, lossless or raw"},
      {{video.string(), "-o", scratch("x.mkv").string(), "--timesteps", "0-1"}, "samples jobs only"},
      {{samples.string(), "-o", scratch("x").string(), "--frames", "0-1"}, "video jobs only"},
  };
  for (const auto& c : cases) {
    const Outcome r = farmRender(c.args);
    EXPECT_EQ(r.exitCode, 2) << c.says;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(scratch("x.mkv")));
  EXPECT_FALSE(fs::exists(scratch("x")));
}

TEST(FarmRenderTask, TheDataRootConfinesDatasets) {
  const fs::path root = scratch("root"), job = scratch("escape.xml");
  fs::create_directories(root);
  writeFile(job, "<job kind=\"image\">\n  <dataset source=\"vdb\" path=\"../escape.xml\"/>\n  <keyframe/>\n</job>\n");
  const Outcome r = farmRender({job.string(), "-o", scratch("e.png").string(), "--data-root", root.string()});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find(job.string() + ":2: dataset path '../escape.xml' steps out"), std::string::npos) << r.err;
}
