// What the scheduler does with a submitted job: it parses it again (a client's
// parse is not trusted), confines datasets to the data root (absolute paths,
// '..' and symlinks out of it are refused with file and line), holds it
// against the limits, and splits it into tasks.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "farm/job/job_parser.h"
#include "scheduler/job_intake.h"

using namespace scheduler;
namespace fs = std::filesystem;
namespace pb = volfarm::wire;

namespace {

const char* kVideo = R"(<job kind="video" name="tour">
  <dataset source="gen:taylor-green" resolution="32" timesteps="3"/>
  <video width="64" height="48" fps="10" duration="%DURATION%" bitrate="1M"/>
  <keyframe azimuth="0" time="0"/>
  <keyframe azimuth="90" time="2"/>
</job>
)";

std::string videoXml(const std::string& duration) {
  std::string s = kVideo;
  return s.replace(s.find("%DURATION%"), 10, duration);
}

std::string vdbJob(const std::string& path) {
  return "<job kind=\"image\" name=\"scan\">\n  <dataset source=\"vdb\" path=\"" + path +
         "\"/>\n  <image width=\"32\" height=\"32\"/>\n  <keyframe/>\n</job>\n";
}

class JobIntake : public ::testing::Test {
 protected:
  void SetUp() override {
    base = fs::temp_directory_path() / ("volfarm-intake-" + std::to_string(::getpid()));
    fs::remove_all(base);
    fs::create_directories(base / "data" / "scans");
    fs::create_directories(base / "outside");
    std::ofstream(base / "data" / "scans" / "a.vdb") << "not read here";
    std::ofstream(base / "outside" / "secret.vdb") << "secret";
    fs::create_symlink(base / "outside" / "secret.vdb", base / "data" / "scans" / "leak.vdb");
    fs::create_symlink(base / "outside", base / "data" / "elsewhere");
    config.dataRoot = (base / "data").string();
  }
  void TearDown() override { fs::remove_all(base); }

  scheduler::Intake accept(const std::string& xml, int queued = 0) {
    pb::SubmitRequest r;
    r.set_job_xml(xml);
    r.set_file_name("/home/user/jobs/job.xml");
    return acceptJob(r, config, queued);
  }
  // The refusal's code and text.
  std::pair<pb::Error::Code, std::string> refusal(const std::string& xml, int queued = 0) {
    try {
      accept(xml, queued);
    } catch (const IntakeError& e) {
      return {e.code(), e.what()};
    }
    return {pb::Error::UNSPECIFIED, "accepted"};
  }

  fs::path base;
  ServerConfig config;
};

}  // namespace

TEST_F(JobIntake, DatasetsResolveInsideTheDataRoot) {
  const scheduler::Intake in = accept(vdbJob("scans/a.vdb"));
  ASSERT_EQ(in.spec.dataset.files.size(), 1u);
  EXPECT_EQ(fs::canonical(in.spec.dataset.files[0]), fs::canonical(base / "data" / "scans" / "a.vdb"));
}

TEST_F(JobIntake, PathsOutOfTheDataRootAreRefusedWithFileAndLine) {
  for (const std::string& path : {std::string("../outside/secret.vdb"), std::string("scans/../../outside/secret.vdb"),
                                  (base / "outside" / "secret.vdb").string(), std::string("scans/leak.vdb"),
                                  std::string("elsewhere/secret.vdb"), std::string("elsewhere/*.vdb")}) {
    SCOPED_TRACE(path);
    const auto [code, text] = refusal(vdbJob(path));
    EXPECT_EQ(code, pb::Error::BAD_JOB) << text;
    EXPECT_EQ(text.rfind("job.xml:2: dataset path", 0), 0u) << text;  // the client's folders are dropped
  }
  EXPECT_NE(refusal(vdbJob("../x.vdb")).second.find("'..'"), std::string::npos);
  EXPECT_NE(refusal(vdbJob("/etc/x.vdb")).second.find("absolute"), std::string::npos);
  EXPECT_NE(refusal(vdbJob("scans/leak.vdb")).second.find("outside the data root"), std::string::npos);
}

TEST_F(JobIntake, TheServerParsesAgainAndSaysWhere) {
  const auto [code, text] = refusal("<job kind=\"video\">\n  <dataset source=\"gen:nothing\"/>\n</job>\n");
  EXPECT_EQ(code, pb::Error::BAD_JOB);
  EXPECT_EQ(text.rfind("job.xml:2: ", 0), 0u) << text;
  EXPECT_EQ(refusal("<job").first, pb::Error::BAD_JOB);
  EXPECT_EQ(refusal("").first, pb::Error::BAD_JOB);
}

TEST_F(JobIntake, LimitsAreHeld) {
  config.maxFrames = 25;
  EXPECT_EQ(refusal(videoXml("3")).first, pb::Error::TOO_LARGE);  // 30 frames
  EXPECT_NE(refusal(videoXml("3")).second.find("30 frames"), std::string::npos);
  EXPECT_NO_THROW(accept(videoXml("2")));
  config.maxPixels = 64 * 47;
  EXPECT_EQ(refusal(videoXml("2")).first, pb::Error::TOO_LARGE);
  config.maxPixels = 1 << 20;
  config.maxQueuedPerClient = 3;
  EXPECT_EQ(refusal(videoXml("2"), 3).first, pb::Error::LIMIT);
  EXPECT_NO_THROW(accept(videoXml("2"), 2));
}

TEST_F(JobIntake, VideosBecomeChunksAndAnAssembly) {
  config.chunkFrames = 8;
  const scheduler::Intake in = accept(videoXml("3"));  // 30 frames
  const JobPlan& p = in.plan;
  EXPECT_EQ(p.total, 30);
  ASSERT_EQ(p.tasks.size(), 5u);  // 0-7, 8-15, 16-23, 24-29, assemble
  EXPECT_EQ(p.tasks[3].first, 24);
  EXPECT_EQ(p.tasks[3].last, 29);
  EXPECT_EQ(p.tasks[3].total, 6);
  EXPECT_EQ(p.tasks[4].kind, TaskKind::Assemble);
  EXPECT_EQ(p.tasks[4].output, "tour.mkv");
  EXPECT_EQ(p.tasks[0].output, "tasks/segment-0000.mkv");
  // One chunk: one task that writes the result itself.
  config.chunkFrames = 100;
  const scheduler::Intake whole = accept(videoXml("3"));
  ASSERT_EQ(whole.plan.tasks.size(), 1u);
  EXPECT_EQ(whole.plan.tasks[0].first, 0);
  EXPECT_EQ(whole.plan.tasks[0].output, "tour.mkv");
}

TEST_F(JobIntake, SamplesBecomeTimeStepChunks) {
  config.chunkFrames = 2;
  const scheduler::Intake in = accept(R"(<job kind="samples" name="s">
  <dataset source="gen:taylor-green" resolution="16" timesteps="5"/>
  <samples zenith-steps="2" azimuth-steps="4" width="16" height="16" timesteps="1-4"/>
</job>)");
  ASSERT_EQ(in.plan.tasks.size(), 3u);  // steps 1-2, 3-4, assemble
  EXPECT_EQ(in.plan.tasks[0].first, 1);
  EXPECT_EQ(in.plan.tasks[1].last, 4);
  EXPECT_EQ(in.plan.total, 4 * 8);
  EXPECT_EQ(in.plan.unit, "views");
}

TEST(JobPlan, TheAutomaticChunkAimsAtTheTaskLength) {
  PlanSettings s;
  s.ranks = 2;
  s.taskSeconds = 60;
  s.samplesPerSecond = 1e6;
  EXPECT_EQ(automaticChunk(4e6, s, 1000), 30);  // 60 s x 2 ranks x 1e6 / 4e6
  EXPECT_EQ(automaticChunk(4e9, s, 1000), 1);
  EXPECT_EQ(automaticChunk(1, s, 200), 200);
  EXPECT_EQ(safeName("../My tour: v2"), "My_tour_v2");
  EXPECT_EQ(safeName("..."), "job");
}
