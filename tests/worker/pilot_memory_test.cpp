// A warm session's memory of its jobs' accuracy pilots (worker/jobs/pilot_memory.h):
// the tasks of one job share a key, and what the pilot depends on changes it.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "farm/job/job_parser.h"
#include "tests/scratch_dir.h"
#include "worker/jobs/pilot_memory.h"
#include "worker/run/task_cli.h"

namespace {

namespace fs = std::filesystem;
using worker::pilotKey;

void write(const fs::path& f, const std::string& text) { std::ofstream(f, std::ios::binary) << text; }

std::string videoXml(const std::string& step) {
  return R"(<job kind="video" name="tour"><dataset source="vdb" path="blob.vdb"/><quality step=")" + step + R"("/>
  <video width="48" height="32" fps="10" duration="2" bitrate="1M"/>
  <keyframe azimuth="20" zenith="70"/><keyframe azimuth="200" zenith="50"/></job>)";
}

class PilotKey : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = farmtest::scratchFolder(::testing::UnitTest::GetInstance()->current_test_info()->name());
    write(dir_ / "blob.vdb", "not read: only stamped");
    write(dir_ / "job.xml", videoXml("1"));
  }
  std::string key(const std::vector<std::string>& extra, int ranks = 2) {
    const farm::JobSpec job = farm::parseJobFile((dir_ / "job.xml").string(), {});
    std::vector<std::string> args = {"farm-render", (dir_ / "job.xml").string(), "--threads", "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    return pilotKey(args, job, ranks, worker::perTaskOptions());  // as render_command.cpp passes them
  }
  fs::path dir_;
};

TEST_F(PilotKey, TheChunksOfAJobShareItAndWhatThePilotDependsOnChangesIt) {
  const std::string first = key({"-o", "segment-0000.mkv", "--frames", "0-9", "--segment", "lossless", "--report",
                                 "tcp://127.0.0.1:1", "--report-task", "7/0", "--report-attempt", "1"});
  ASSERT_FALSE(first.empty());
  // Another chunk of the same job: only the span, the output and the report differ.
  EXPECT_EQ(key({"--output=segment-0001.mkv", "--frames", "10-19", "--segment", "lossless", "--report",
                 "tcp://127.0.0.1:1", "--report-task", "7/1", "--report-attempt", "2", "--no-preview"}),
            first);
  EXPECT_NE(key({"-o", "segment-0000.mkv", "--frames", "0-9"}, 3), first) << "other ranks";
  EXPECT_NE(key({"-o", "segment-0000.mkv", "--frames", "0-9", "--marcher", "scalar"}), first) << "another option";
  write(dir_ / "job.xml", videoXml("0.5"));
  EXPECT_NE(key({"-o", "segment-0000.mkv", "--frames", "0-9"}), first) << "the job file changed";
  write(dir_ / "job.xml", videoXml("1"));
  const std::string again = key({"-o", "x.mkv"});
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  write(dir_ / "blob.vdb", "new data");
  EXPECT_NE(key({"-o", "x.mkv"}), again) << "the dataset's files changed";
}

TEST(PilotMemory, KeepsTheMostRecentlyUsedWithinItsCapacity) {
  worker::PilotMemory m(2);
  worker::KeptPilotOutcome a, b, c;
  a.pilotSeconds = 1, b.pilotSeconds = 2, c.pilotSeconds = 3;
  m.keep("a", a);
  m.keep("b", b);
  ASSERT_TRUE(m.find("a"));  // a is now the most recent
  m.keep("c", c);            // b goes
  EXPECT_FALSE(m.find("b"));
  ASSERT_TRUE(m.find("a"));
  EXPECT_EQ(m.find("a")->pilotSeconds, 1);
  EXPECT_EQ(m.find("c")->pilotSeconds, 3);
  EXPECT_EQ(m.size(), 2u);
}

}  // namespace

namespace {

// The per-task options come from addTaskOptions itself: each it adds (but
// --data-root, which shapes what the job reads) and the output, flags without a value.
TEST(PilotKeyOptions, AreTheTaskOptionsAndTheOutput) {
  const std::vector<worker::OptionName> perTask = worker::perTaskOptions();
  const auto find = [&](const std::string& name) -> const worker::OptionName* {
    for (const worker::OptionName& o : perTask)
      if (o.name == name) return &o;
    return nullptr;
  };
  for (const char* name : {"-o", "--output", "--frames", "--segment", "--timesteps", "--report", "--report-task",
                           "--report-attempt", "--report-server-key", "--report-interval"}) {
    ASSERT_NE(find(name), nullptr) << name;
    EXPECT_TRUE(find(name)->takesValue) << name;
  }
  ASSERT_NE(find("--no-preview"), nullptr);
  EXPECT_FALSE(find("--no-preview")->takesValue);
  EXPECT_EQ(find("--data-root"), nullptr);
  EXPECT_EQ(find("--help"), nullptr);
}

}  // namespace
