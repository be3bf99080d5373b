// Warm sessions (scheduler/sessions/, worker/serve/): a task run in a
// `farm-render --serve` session writes what a cold `mpirun farm-render` of
// the same command writes, for every job kind, and for a time series whose
// steps the session already holds; a dataset changed on disk is read again.
// The session launcher is the real one (CURVE on loopback, mpirun sessions);
// the cold runs are real farm-render launches.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <regex>
#include <optional>
#include <thread>

#include <sys/resource.h>

#include "farm/image/image_io.h"
#include "farm/io/vdb_file.h"
#include "proto/curve_keys.h"
#include "scheduler/local_launcher.h"
#include "scheduler/sessions/session_budget.h"
#include "scheduler/sessions/session_launcher.h"
#include "tests/scheduler/front_door_jobs.h"
#include "tests/scheduler/reference_run.h"
#include "tests/scratch_dir.h"
#include "worker/groups/memory_model.h"

namespace {

using namespace farmtest;
using scheduler::LaunchPoll;
using scheduler::LaunchSpec;
using scheduler::LaunchStatus;

// A small time series on disk: three steps of a moving blob, 24^3.
void writeSeries(const fs::path& dir, float shift) {
  for (int t = 0; t < 3; ++t) {
    farm::DenseVolume v;
    v.dims = {24, 24, 24};
    v.values.resize(size_t(24 * 24 * 24));
    for (int z = 0; z < 24; ++z)
      for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 24; ++x) {
          const float cx = 8 + 4 * t + shift, d2 = (x - cx) * (x - cx) + (y - 12.f) * (y - 12.f) + (z - 12.f) * (z - 12.f);
          v.values[v.index(x, y, z)] = std::exp(-d2 / 30.f) + 0.3f * std::sin(0.4f * float(x + y)) * std::exp(-d2 / 120.f);
        }
    farm::writeVdb((dir / ("step-" + std::to_string(t) + ".vdb")).string(), v, -INFINITY, "density");
  }
}

std::string header(const std::string& kind, const std::string& name) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<job kind=")" + kind + R"(" name=")" + name + R"(">
  <dataset source="vdb" path="series/step-*.vdb"/>
  <quality step="1"/>
  <effects time-blend="true"/>
  <transfer curves="4" sigma="0.06"/>
)";
}
std::string imageJob(double time) {
  return header("image", "still") + R"(  <image width="40" height="32" format="png"/>
  <keyframe azimuth="30" zenith="60" time=")" + std::to_string(time) + R"(">
    <range index="1" color="#2a6fdb" alpha="0.5"/><range index="3" color="#f2c14e" alpha="0.9"/>
  </keyframe>
</job>
)";
}
std::string videoJob() {
  return header("video", "tour") + R"(  <video width="48" height="32" fps="10" duration="2" bitrate="1M"/>
  <keyframe azimuth="20" zenith="70" time="0"><annotation>start</annotation></keyframe>
  <keyframe azimuth="200" zenith="50" time="2"><annotation>end</annotation></keyframe>
</job>
)";
}
std::string samplesJob() {
  return header("samples", "set") + R"(  <samples zenith-steps="2" azimuth-steps="3" width="24" height="24" jpeg-quality="70" timesteps="all"/>
</job>
)";
}

class WarmSession : public ::testing::Test {
 protected:
  void SetUp() override {
    setMpiEnvironment();
    root_ = scratchFolder("warm-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(root_ / "series");
    writeSeries(root_ / "series", 0);
    writeFile(root_ / "image.xml", imageJob(1.5));
    writeFile(root_ / "video.xml", videoJob());
    writeFile(root_ / "samples.xml", samplesJob());
    start({});
  }
  // (Re)starts the session launcher; `memory`: its budget per node; `maxRanks`: the ranks all sessions hold;
  // `maxSessions`, `maxHold`: a site's limits (--session-max, --session-max-hold).
  void start(const std::optional<std::pair<uint64_t, std::string>>& memory, int maxRanks = 0, int maxSessions = 0,
             double maxHold = 0) {
    sessions_.reset();
    const wire::CurveKeyPair keys = wire::generateCurveKeyPair();
    scheduler::SessionLauncherOptions o;
    o.serverPublicKey = keys.publicKey;
    o.serverSecretKey = keys.secretKey;
    o.farmRender = program("worker/farm-render");
    o.stateDir = (root_ / "sessions").string();
    o.idleSeconds = 60;
    if (memory) o.memoryPerNode = memory->first, o.holdPerRank = memory->second;
    o.maxRanks = maxRanks;
    o.maxSessions = maxSessions;
    o.maxHoldSeconds = maxHold;
    if (!inner_) inner_ = std::make_unique<scheduler::LocalLauncher>();
    sessions_ = std::make_unique<scheduler::SessionLauncher>(*inner_, o);
  }
  void TearDown() override { sessions_.reset(); }

  // farm-render's arguments for `job` into `out` (as the dispatcher gives them, without --report).
  std::vector<std::string> args(const std::string& job, const fs::path& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> a = {(root_ / job).string(), "-o", out.string(), "--data-root", root_.string(),
                                  "--threads", "1", "--log-level", "info"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  // The task in a session, to its end: its exit code.
  int warm(const std::vector<std::string>& a, const std::string& name, const std::string& hosts = "") {
    return waitFor(give(a, name, 2, hosts), name);
  }
  // The task given to a session (started for it, if need be): its launch id.
  // `hosts`: mpirun's --host list ("" for this machine), part of the session's shape.
  std::string give(const std::vector<std::string>& a, const std::string& name, int ranks = 2,
                   const std::string& hosts = "") {
    const std::string id = sessions_->launch(spec(a, name, ranks, hosts));
    EXPECT_EQ(id.rfind("session:", 0), 0u) << id;
    return id;
  }
  // The launch the dispatcher asks for: farm-render with `a`, naming the task.
  LaunchSpec spec(const std::vector<std::string>& a, const std::string& name, int ranks = 2,
                  const std::string& hosts = "") {
    LaunchSpec s;
    s.name = name;
    s.argv = {program("worker/farm-render")};
    s.argv.insert(s.argv.end(), a.begin(), a.end());
    s.argv.insert(s.argv.end(), {"--report-task", name, "--report-attempt", "1"});  // names the task only
    s.ranks = ranks;
    s.hosts = hosts;
    std::string file = name;
    std::replace(file.begin(), file.end(), '/', '-');
    s.logPath = (root_ / (file + ".log")).string();
    return s;
  }
  int waitFor(const std::string& id, const std::string& name) {
    const auto start = Clock::now();
    while (since(start) < 120) {
      const LaunchPoll p = sessions_->poll({id})[id];
      if (p.status == LaunchStatus::Exited || p.status == LaunchStatus::Gone) return p.exitCode;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ADD_FAILURE() << "task " << name << " did not end within 120 s";
    return -1;
  }
  // The same command as a cold launch.
  int cold(const std::vector<std::string>& a) {
    std::vector<std::string> cmd = {MPIEXEC, "-np", "2", "--bind-to", "none", program("worker/farm-render")};
    cmd.insert(cmd.end(), a.begin(), a.end());
    const Outcome r = run(cmd, 120);
    EXPECT_EQ(r.exitCode, 0) << r.err;
    return r.exitCode;
  }
  std::string sessionLog() const {
    std::string all;
    for (const auto& e : fs::directory_iterator(root_ / "sessions"))
      if (e.path().extension() == ".log") all += readFile(e.path());
    return all;
  }
  static void expectSameFolder(const fs::path& a, const fs::path& b) {
    std::vector<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(a)) {
      if (!e.is_regular_file()) continue;
      const fs::path rel = fs::relative(e.path(), a);
      names.push_back(rel.string());
      ASSERT_TRUE(fs::exists(b / rel)) << rel;
      EXPECT_TRUE(readFile(e.path()) == readFile(b / rel)) << rel << " differs";
    }
    size_t count = 0;
    for (const auto& e : fs::recursive_directory_iterator(b)) count += e.is_regular_file();
    EXPECT_EQ(count, names.size());
    EXPECT_GT(names.size(), 3u);
  }

  fs::path root_;
  std::unique_ptr<scheduler::LocalLauncher> inner_;
  std::unique_ptr<scheduler::SessionLauncher> sessions_;
};

TEST_F(WarmSession, EveryJobKindIsTheColdLaunchBitForBit) {
  const fs::path w = root_ / "warm", c = root_ / "cold";
  fs::create_directories(w), fs::create_directories(c);
  // One session takes them all: the same dataset on the same 2 ranks.
  ASSERT_EQ(warm(args("image.xml", w / "still.png"), "1/0"), 0);
  ASSERT_EQ(warm(args("video.xml", w / "tour.mkv"), "2/0"), 0);
  ASSERT_EQ(warm(args("video.xml", w / "segment.mkv", {"--frames", "5-14", "--segment", "lossless"}), "3/0"), 0);
  ASSERT_EQ(warm(args("samples.xml", w / "set", {"--timesteps", "1-2"}), "4/0"), 0);
  EXPECT_EQ(sessions_->sessionsStarted(), 1);
  ASSERT_EQ(sessions_->sessions().size(), 1u);

  ASSERT_EQ(cold(args("image.xml", c / "still.png")), 0);
  ASSERT_EQ(cold(args("video.xml", c / "tour.mkv")), 0);
  ASSERT_EQ(cold(args("video.xml", c / "segment.mkv", {"--frames", "5-14", "--segment", "lossless"})), 0);
  ASSERT_EQ(cold(args("samples.xml", c / "set", {"--timesteps", "1-2"})), 0);

  EXPECT_TRUE(readFile(w / "still.png") == readFile(c / "still.png")) << "the PNG files differ";
  for (const char* video : {"tour.mkv", "segment.mkv"}) {
    const auto a = decodedFrames(w / video), b = decodedFrames(c / video);
    ASSERT_EQ(a.size(), b.size()) << video;
    EXPECT_EQ(a.size(), std::string(video) == "tour.mkv" ? 20u : 10u);
    for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(a[i].rgb == b[i].rgb) << video << " frame " << i;
  }
  expectSameFolder(w / "set", c / "set");
  // Every task's own output went to its own log, as a cold launch's does.
  EXPECT_NE(readFile(root_ / "2-0.log").find("render statistics"), std::string::npos);
  // The segment's task took the video's pilot from the whole video's task
  // (the same job in the same session), and its frames are still the cold launch's.
  const std::string kept = "accuracy: pilot kept from an earlier task of this job in this session";
  EXPECT_EQ(readFile(root_ / "2-0.log").find(kept), std::string::npos);
  EXPECT_NE(readFile(root_ / "3-0.log").find(kept), std::string::npos) << readFile(root_ / "3-0.log");
}

TEST_F(WarmSession, ATimeSeriesTheSessionHoldsIsNotLoadedAgainAndRendersTheSame) {
  const fs::path w = root_ / "warm", c = root_ / "cold";
  fs::create_directories(w), fs::create_directories(c);
  ASSERT_EQ(warm(args("video.xml", w / "first.mkv"), "1/0"), 0);
  ASSERT_EQ(warm(args("video.xml", w / "second.mkv"), "1/1"), 0);
  ASSERT_EQ(sessions_->sessionsStarted(), 1);
  // The second task found every step it needed held: no load at all. (The
  // session's log comes through mpirun's output forwarding: a moment late.)
  const std::regex first("task 1/0#1 ended \\(exit code 0\\) in [0-9.]+ s; rank 0's steps: 0 held, [1-9][0-9]* loaded");
  const std::regex second("task 1/1#1 ended \\(exit code 0\\) in [0-9.]+ s; rank 0's steps: [1-9][0-9]* held, 0 loaded");
  EXPECT_TRUE(eventually([&] { return std::regex_search(sessionLog(), second); }, 10)) << sessionLog();
  EXPECT_TRUE(std::regex_search(sessionLog(), first)) << sessionLog();
  EXPECT_GT(sessions_->sessions()[0].heldBytes, 0u);
  ASSERT_EQ(cold(args("video.xml", c / "tour.mkv")), 0);
  const auto a = decodedFrames(w / "second.mkv"), b = decodedFrames(c / "tour.mkv"), f = decodedFrames(w / "first.mkv");
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), f.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].rgb == b[i].rgb) << "frame " << i;
    EXPECT_TRUE(f[i].rgb == b[i].rgb) << "frame " << i;
  }
}

TEST_F(WarmSession, DataChangedOnDiskIsReadByTheNextTask) {
  ASSERT_EQ(warm(args("image.xml", root_ / "before.png"), "1/0"), 0);
  writeSeries(root_ / "series", 3.0f);  // the blob moves: new files under the same names
  ASSERT_EQ(warm(args("image.xml", root_ / "after.png"), "2/0"), 0);
  EXPECT_EQ(sessions_->sessionsStarted(), 1);
  ASSERT_EQ(cold(args("image.xml", root_ / "cold-after.png")), 0);
  EXPECT_TRUE(readFile(root_ / "before.png") != readFile(root_ / "after.png")) << "the change was not seen";
  EXPECT_TRUE(readFile(root_ / "after.png") == readFile(root_ / "cold-after.png")) << "not the cold launch's image";
}

TEST_F(WarmSession, AnotherDatasetGetsASessionOfItsOwnAndARefusedTaskEndsAlone) {
  writeFile(root_ / "gen.xml", smallImage("gen", 32));
  ASSERT_EQ(warm(args("image.xml", root_ / "a.png"), "1/0"), 0);
  ASSERT_EQ(warm(args("gen.xml", root_ / "b.png"), "2/0"), 0);
  EXPECT_EQ(sessions_->sessionsStarted(), 2);  // another dataset: another session
  // A job the session cannot start (its output folder is missing) fails alone; the session goes on.
  EXPECT_EQ(warm(args("image.xml", root_ / "missing" / "c.png"), "3/0"), 2);
  EXPECT_EQ(warm(args("image.xml", root_ / "c.png"), "4/0"), 0);
  EXPECT_EQ(sessions_->sessionsStarted(), 2);
}

// What a session says its ranks use on a node is memory_model.h's model of
// them: the libraries once per node, and per rank its base and what it holds
// (the volume: every rank of an image job's groups of one holds all of it).
// Measured 0.88-0.98x the model (1 and 3 ranks of 24^3: 75 and 99 MiB;
// 2 ranks of 256^3: 274 MiB); the test allows 0.5-1.25x. A rank more adds
// its base, not the libraries again: the sum of the ranks' resident sets,
// the figure before, counted them in each (1 rank 75 MiB, 3 ranks 224 MiB).
TEST_F(WarmSession, ASessionsMeasuredPeakIsTheMemoryModels) {
  std::map<int, uint64_t> small;  // the figure of 24^3 by ranks
  for (const auto& [ranks, size] : {std::pair{1, 24}, std::pair{3, 24}, std::pair{2, 256}}) {
    const std::string job = "gen" + std::to_string(size) + ".xml";
    std::string xml = smallImage("gen", 48);
    xml.replace(xml.find("resolution=\"24\""), 15, "resolution=\"" + std::to_string(size) + "\"");
    writeFile(root_ / job, xml);
    const std::string task = std::to_string(ranks) + "/" + std::to_string(size);
    ASSERT_EQ(waitFor(give(args(job, root_ / ("peak-" + std::to_string(ranks) + ".png")), task, ranks), task), 0);
    uint64_t figure = 0;  // the task's peak, in the beat after its end
    eventually(
        [&] {
          for (const auto& s : sessions_->sessions())
            if (s.ranks == ranks && s.tasksDone == 1) figure = s.nodePeakBytes;
          return figure > 0;
        },
        10);
    ASSERT_GT(figure, 0u) << "the session did not report its memory";
    const farm::Bounds3i whole({0, 0, 0}, {size, size, size});
    const uint64_t model = worker::nodeBytes(ranks, worker::heldVolumeBytes(whole, 1) + worker::frameBufferBytes(48, 48));
    const double ratio = double(figure) / double(model);
    std::printf("%d ranks of %d^3: %.1f MiB on the node, model %.1f MiB (%.2fx)\n", ranks, size, figure / 1048576.0,
                model / 1048576.0, ratio);
    EXPECT_GE(ratio, 0.5) << task;
    EXPECT_LE(ratio, 1.25) << task;
    if (size == 24) small[ranks] = figure;
    sessions_.reset();  // one session at a time on the node: its figure is its own
    start({});
  }
  EXPECT_LE(small[3] - small[1], 2 * 2 * worker::kRankBaseBytes) << "two ranks more cost their base, not the libraries";
}

// The sessions on a node never hold more than its budget: a session of
// another dataset and shape starts only after the idle one that leaves it no
// room has ended (evicted, least recently used first, and logged), and the
// sessions' processes, sampled all along, stay within the budget. (The other
// dataset's tasks name this machine in mpirun's --host list, another shape:
// an idle session of the same shape would take them, by the placement rule.)
TEST_F(WarmSession, AMemoryBudgetEvictsTheIdleSessionBeforeTheNextStarts) {
  writeFile(root_ / "gen.xml", smallImage("gen", 32));
  // What a session uses here, learnt with no budget: at its start, and after a task of each dataset.
  ASSERT_EQ(warm(args("image.xml", root_ / "a0.png"), "1/0"), 0);
  const std::string here = "localhost:2";
  ASSERT_EQ(warm(args("gen.xml", root_ / "b0.png"), "2/0", here), 0);
  uint64_t taskPeak = 0;
  for (const auto& s : sessions_->sessions()) taskPeak = std::max(taskPeak, s.nodePeakBytes);
  ASSERT_GT(taskPeak, 0u) << "the sessions did not report their memory";
  // A budget with room for one session (its estimate before its first task,
  // 2 ranks x (16 MiB held + a rank's start), or its peak), not for two.
  const uint64_t MiB = 1 << 20, launcher = scheduler::SessionBudget::kLauncherBytes;
  const uint64_t firstEstimate = 2 * (16 * MiB + scheduler::SessionBudget::kRankStartBytes) + launcher;  // before any session has said what a rank costs
  const uint64_t budget = std::max(firstEstimate, taskPeak + launcher) + 8 * MiB;
  start({{budget, "16M"}});
  MemoryProbe probe(sessions_->endpoint());
  ASSERT_EQ(warm(args("image.xml", root_ / "a1.png"), "3/0"), 0);
  ASSERT_EQ(sessions_->sessions().size(), 1u);
  const int64_t first = sessions_->sessions()[0].id;
  // Another dataset: the idle session is evicted, and has ended before the new one starts.
  const std::string b1 = give(args("gen.xml", root_ / "b1.png"), "4/0", 2, here);
  EXPECT_TRUE(processesMentioning("--session-id " + std::to_string(first) + " ").empty())
      << "the evicted session still runs beside the new one";
  ASSERT_EQ(waitFor(b1, "4/0"), 0);
  ASSERT_EQ(sessions_->sessions().size(), 1u);
  EXPECT_NE(sessions_->sessions()[0].id, first);
  ASSERT_EQ(warm(args("image.xml", root_ / "a2.png"), "5/0"), 0);  // and back
  EXPECT_EQ(sessions_->sessionsStarted(), 3);
  EXPECT_EQ(sessions_->sessionsEvicted(), 2);
  EXPECT_EQ(sessions_->sessions().size(), 1u);
  EXPECT_GT(probe.peakBytes(), 0u);
  EXPECT_LE(probe.peakBytes(), budget) << "the sessions' processes used more than the budget";
  EXPECT_TRUE(readFile(root_ / "a0.png") == readFile(root_ / "a2.png"));
  EXPECT_TRUE(readFile(root_ / "b0.png") == readFile(root_ / "b1.png"));
  // With room for both, nothing is evicted.
  start({{2 * budget + 64 * MiB, "16M"}});
  ASSERT_EQ(warm(args("image.xml", root_ / "a3.png"), "6/0"), 0);
  ASSERT_EQ(warm(args("gen.xml", root_ / "b3.png"), "7/0", here), 0);
  EXPECT_EQ(sessions_->sessions().size(), 2u);
  EXPECT_EQ(sessions_->sessionsEvicted(), 0);
}

// The placement rule (session_launcher.h, docs/scheduler.md "Which
// session"): three datasets cycling through two 1-rank slots, as the
// dispatcher runs them (the next task when one ends), start two sessions and
// end none: a task whose data no idle session holds goes to the idle one,
// which loads it beside its own, rather than evicting it for a new session.
// (Before the rule, each such task evicted the idle session and started one.)
// A task of another shape (2 ranks) still ends the idle ones to get its ranks.
TEST_F(WarmSession, ASessionCountAndAMaximumHoldBoundWhatSessionsHold) {
  // --session-max 1: a task of another shape evicts the idle session; while the one session is busy, a task
  // of another shape runs as a launch of its own.
  start({}, 0, 1);
  writeFile(root_ / "lobb.xml", smallImage("lobb", 24));
  ASSERT_EQ(warm(args("image.xml", root_ / "a.png"), "1/0"), 0);
  ASSERT_EQ(waitFor(give(args("lobb.xml", root_ / "b.png"), "2/0", 1), "2/0"), 0);
  EXPECT_EQ(sessions_->sessionsStarted(), 2);
  EXPECT_EQ(sessions_->sessionsEvicted(), 1);
  const std::string busy = give(args("lobb.xml", root_ / "c.png"), "3/0", 1);
  const std::string cold = sessions_->launch(spec(args("image.xml", root_ / "d.png"), "4/0", 2));
  EXPECT_EQ(cold.rfind("local:", 0), 0u) << "the count is full and its session busy: " << cold;
  EXPECT_EQ(waitFor(busy, "3/0"), 0);
  EXPECT_EQ(waitFor(cold, "4/0"), 0);
  EXPECT_TRUE(readFile(root_ / "d.png") == readFile(root_ / "a.png"));
  EXPECT_EQ(sessions_->sessionsStarted(), 2);

  // --session-max-hold 6: a session that has held its ranks that long takes no task and ends once idle.
  start({}, 0, 0, 6);
  const auto begun = Clock::now();  // the session starts with its first task, just after
  ASSERT_EQ(warm(args("image.xml", root_ / "e.png"), "5/0"), 0);
  ASSERT_EQ(warm(args("image.xml", root_ / "f.png"), "6/0"), 0);
  if (since(begun) < 5) {  // else the machine was too slow to tell (a session's start is about 1 s)
    EXPECT_EQ(sessions_->sessionsStarted(), 1) << "within its hold, the session takes the next task";
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(std::max(0.0, 6.3 - since(begun))));
  ASSERT_EQ(warm(args("image.xml", root_ / "g.png"), "7/0"), 0);
  EXPECT_EQ(sessions_->sessionsStarted(), 2) << "past its hold, the session took no task";
  EXPECT_TRUE(eventually(
      [&] {
        sessions_->housekeeping();  // reaps the ended one
        return sessions_->sessions().size() == 1;
      },
      15));
  EXPECT_TRUE(readFile(root_ / "g.png") == readFile(root_ / "e.png"));
}

TEST_F(WarmSession, ThreeDatasetsInTwoSlotsStartTwoSessionsAndEvictNone) {
  start({}, 2);
  writeFile(root_ / "lobb.xml", smallImage("lobb", 24));
  std::string shells = smallImage("shells", 24);
  shells.replace(shells.find("marschner-lobb"), 14, "sphere-shells");
  writeFile(root_ / "shells.xml", shells);
  const std::vector<std::string> jobs = {"image.xml", "lobb.xml", "shells.xml"};
  constexpr int kTasks = 12;
  std::map<std::string, int> live;  // launch id -> task
  std::vector<int> exits(kTasks, -99);
  const auto output = [&](int t) { return root_ / ("out-" + std::to_string(t) + ".png"); };
  const auto begun = Clock::now();
  for (int next = 0; (next < kTasks || !live.empty()) && since(begun) < 200;) {
    while (live.size() < 2 && next < kTasks) {
      live[give(args(jobs[next % 3], output(next)), std::to_string(next) + "/0", 1)] = next;
      ++next;
    }
    std::vector<std::string> ids;
    for (const auto& [id, t] : live) ids.push_back(id);
    for (const auto& [id, p] : sessions_->poll(ids))
      if (p.status == LaunchStatus::Exited || p.status == LaunchStatus::Gone) exits[live[id]] = p.exitCode, live.erase(id);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (int t = 0; t < kTasks; ++t) EXPECT_EQ(exits[t], 0) << "task " << t;
  EXPECT_EQ(sessions_->sessionsStarted(), 2);
  EXPECT_EQ(sessions_->sessionsEvicted(), 0);
  EXPECT_GE(sessions_->sessionsReused(), 1);
  ASSERT_EQ(sessions_->sessions().size(), 2u);
  size_t held = 0;
  for (const auto& s : sessions_->sessions()) held += s.datasets.size();
  EXPECT_GE(held, 3u) << "every dataset is held by a session";
  // A session that took other data renders what a fresh one does (the first of each was one).
  for (int t = 3; t < kTasks; ++t)
    EXPECT_TRUE(readFile(output(t)) == readFile(output(t % 3))) << "task " << t << " differs from task " << t % 3;

  // Another shape: the 2 ranks are held by idle sessions of 1 rank, which end for it.
  ASSERT_EQ(warm(args("image.xml", root_ / "wide.png"), "20/0"), 0);
  EXPECT_EQ(sessions_->sessionsStarted(), 3);
  EXPECT_EQ(sessions_->sessionsEvicted(), 2);
}

// An idle session costs the scheduler nothing between its beats: the session
// thread sleeps until a message, a task to send or its next due turn, and a
// task given to the idle session is still sent at once. (Polling every 5 ms,
// it woke about 600 times in these 3 s.)
TEST_F(WarmSession, AnIdleSessionDoesNotKeepTheSchedulerAwake) {
  ASSERT_EQ(warm(args("image.xml", root_ / "first.png"), "1/0"), 0);
  rusage before{}, after{};
  getrusage(RUSAGE_SELF, &before);  // every thread of this process: the session thread, ZeroMQ's
  std::this_thread::sleep_for(std::chrono::seconds(3));
  getrusage(RUSAGE_SELF, &after);
  const long wakeUps = after.ru_nvcsw - before.ru_nvcsw;
  EXPECT_LT(wakeUps, 100) << "the launcher's threads slept " << wakeUps << " times in 3 s of an idle session";
  const auto given = Clock::now();
  ASSERT_EQ(warm(args("image.xml", root_ / "second.png"), "2/0"), 0);
  EXPECT_LT(since(given), 20.0);
  EXPECT_EQ(sessions_->sessionsStarted(), 1);
  EXPECT_TRUE(readFile(root_ / "first.png") == readFile(root_ / "second.png"));
}

}  // namespace
