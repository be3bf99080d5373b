// Warm sessions under Slurm, on the local cluster (a CTest fixture brings it
// up and down): a session is one allocation (`srun farm-render --serve`) that
// takes a job's tasks one after another and writes what a cold run writes,
// leaves the queue after its idle time, costs its task one retry when it is
// killed, ends with its task when that is cancelled, is not left running
// unknown by a scheduler that restarts, and keeps to the memory budget before
// its allocation is asked for.
#include <gtest/gtest.h>
#include <signal.h>

#include <cstdlib>
#include <regex>

#include "tests/scheduler/farm_harness.h"
#include "tests/scheduler/front_door_jobs.h"
#include "tests/scheduler/reference_run.h"
#include "tests/scheduler/session_probes.h"
#include "tests/slurm/slurm_cluster.h"

using namespace farmtest;

namespace {

// The Slurm job of a session, once it runs ("session N: runs on NODE (slurm:ID)"); "" before.
// The session's Slurm job, from the scheduler's log: the session launcher
// learns it at its Slurm poll (once a second), which can come after the task
// has reported, so it is waited for.
std::string allocationOf(const Farm& farm, const std::string& session) {
  const std::regex runs("session " + session + ": runs on [^ ]+ \\(slurm:([0-9]+)\\)");
  std::string job;
  eventually(
      [&] {
        const std::string log = farm.schedulerLog();
        std::smatch m;
        if (std::regex_search(log, m, runs)) job = m[1].str();
        return !job.empty();
      },
      10);
  return job;
}

std::string squeueState(const std::string& job) { return run({"squeue", "-h", "-j", job, "-o", "%T"}, 20).out; }

std::vector<std::string> slurmSessionArgs(std::vector<std::string> more = {}) {
  std::vector<std::string> args = {"--launcher", "slurm", "--sessions"};
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

}  // namespace

TEST(SlurmSessions, AJobsTasksRunInOneAllocationAndWriteTheColdRunsFrames) {
  REQUIRE_SLURM();
  Farm farm("slurm-sessions", slurmSessionArgs({"--chunk-frames", "10"}));
  farm.start();
  const std::string xml = smallVideo(2);  // 20 frames: 2 render tasks + assembly
  const std::string id = farm.submit(xml);
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  const auto started = sessionsStarted(farm);
  ASSERT_EQ(started.size(), 1u) << farm.schedulerLog();
  for (const auto& [task, n] : attemptsPerTask(farm.dir / "queue.sqlite", std::stoi(id))) EXPECT_EQ(n, 1) << task;
  const std::string job = allocationOf(farm, started[0]);
  ASSERT_FALSE(job.empty()) << "the session is a Slurm allocation\n" << farm.schedulerLog();
  EXPECT_EQ(countOf(farm.schedulerLog(), "launched slurm:"), 0u) << "no render task was a batch job of its own";
  // The second task ran warm: the allocation's ranks held a time step of the first.
  const fs::path logFile = farm.dir / "out" / "sessions" / ("session-" + started[0] + ".log");
  const std::regex second("task 1/1#1 ended \\(exit code 0\\) in [0-9.]+ s; rank 0's steps: [1-9][0-9]* held");
  EXPECT_TRUE(eventually([&] { return std::regex_search(readFile(logFile), second); }, 10)) << readFile(logFile);
  EXPECT_NE(readFile(logFile).find("task 1/0#1 ended (exit code 0)"), std::string::npos) << readFile(logFile);
  // Idle, it holds its allocation (--session-idle 30 under Slurm by default).
  EXPECT_NE(squeueState(job).find("RUNNING"), std::string::npos) << "the allocation is held while idle";
  expectSingleRunsFrames(farm, id, xml, 20);
}

TEST(SlurmSessions, AnIdleAllocationLeavesTheQueueAfterTheIdleTime) {
  REQUIRE_SLURM();
  Farm farm("slurm-sessions-idle", slurmSessionArgs({"--session-idle", "2", "--session-max-hold", "600"}));
  farm.start();
  const std::string xml = smallImage();
  const std::string id = farm.submit(xml);
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  const auto started = sessionsStarted(farm);
  ASSERT_EQ(started.size(), 1u) << farm.schedulerLog();
  const std::string job = allocationOf(farm, started[0]);
  ASSERT_FALSE(job.empty()) << farm.schedulerLog();
  EXPECT_TRUE(waitForSlurmJob(job, 30)) << "the idle allocation is still in the queue\n" << farm.schedulerLog();
  EXPECT_NE(farm.schedulerLog().find("session " + started[0] + " (2 ranks, 1 tasks): idle for"), std::string::npos)
      << farm.schedulerLog();
  // It ended cleanly (told to end, not killed), within the time limit --session-max-hold gave it: 600 s + 300 s.
  EXPECT_EQ(scontrolField(job, "JobState"), "COMPLETED");
  EXPECT_EQ(scontrolField(job, "TimeLimit"), "00:15:00");
  // The image is the cold run's, byte for byte.
  const fs::path out = farm.dir / "fetched.png";
  ASSERT_EQ(farm.client({"fetch", id, "-o", out.string()}).exitCode, 0);
  EXPECT_EQ(readFile(out), readFile(singleRun(farm.dir, xml, "single.png")));
}

TEST(SlurmSessions, AKilledAllocationCostsItsTaskOneRetryInAFreshOne) {
  REQUIRE_SLURM();
  Farm farm("slurm-sessions-kill", slurmSessionArgs({"--chunk-frames", "20"}));
  farm.start();
  // 60 frames: 3 tasks, each long enough (about a second here) to be caught running.
  const std::string xml = smallVideo(6, "tour", 384, 256);
  const std::string id = farm.submit(xml);
  const std::string session = runningSession(farm, "1/1", 120);
  ASSERT_FALSE(session.empty()) << farm.status(id) << farm.schedulerLog();
  for (pid_t p : ranksOf(session)) kill(p, SIGSTOP);  // caught mid-task whatever the machine's speed
  const std::string job = allocationOf(farm, session);
  ASSERT_FALSE(job.empty()) << farm.schedulerLog();
  ASSERT_EQ(run({"scancel", "--signal=KILL", "--full", job}, 20).exitCode, 0);
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  const auto n = attemptsPerTask(farm.dir / "queue.sqlite", std::stoi(id));
  EXPECT_EQ(n.at(1), 2) << farm.status(id);
  EXPECT_EQ(n.at(0), 1);
  EXPECT_EQ(n.at(2), 1);
  const auto started = sessionsStarted(farm);
  ASSERT_EQ(started.size(), 2u) << "the retry ran in a fresh allocation\n" << farm.schedulerLog();
  EXPECT_NE(allocationOf(farm, started[1]), job);
  EXPECT_NE(farm.schedulerLog().find("session " + session + ": ended during task 1/1#1"), std::string::npos)
      << farm.schedulerLog();
  EXPECT_TRUE(waitForSlurmJob(job, 10));
  EXPECT_TRUE(eventually([&] { return ranksOf(session).empty(); }, 10)) << "the killed session's ranks are gone";
  expectSingleRunsFrames(farm, id, xml, 60);
}

TEST(SlurmSessions, ARestartedSchedulerEndsAnAllocationNoRecordNames) {
  REQUIRE_SLURM();
  Farm farm("slurm-sessions-restart", slurmSessionArgs({"--session-idle", "120"}));
  farm.start();
  const std::string id = farm.submit(smallImage());
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  const auto started = sessionsStarted(farm);
  ASSERT_EQ(started.size(), 1u);
  const std::string job = allocationOf(farm, started[0]);
  ASSERT_FALSE(job.empty()) << farm.schedulerLog();
  ASSERT_NE(squeueState(job).find("RUNNING"), std::string::npos);
  // Killed as if between sbatch and the session's record: only Slurm knows the allocation, by its name.
  farm.kill9();
  fs::remove(farm.dir / "out" / "sessions" / ("session-" + started[0] + ".launch"));
  farm.start();
  EXPECT_TRUE(eventually(
      [&] { return farm.schedulerLog().find("ending session launch slurm:" + job + " ") != std::string::npos; }, 10))
      << farm.schedulerLog();
  EXPECT_TRUE(waitForSlurmJob(job, 15)) << "an allocation was left running unknown";
  EXPECT_TRUE(eventually([&] { return ranksOf(started[0]).empty(); }, 10));
  // The next job starts an allocation of its own.
  const std::string next = farm.submit(smallImage("again"));
  ASSERT_EQ(farm.client({"watch", next}).exitCode, 0) << farm.schedulerLog();
  EXPECT_EQ(sessionsStarted(farm).size(), 2u);
}

TEST(SlurmSessions, CancelEndsTheAllocationOfItsTask) {
  REQUIRE_SLURM();
  Farm farm("slurm-sessions-cancel", slurmSessionArgs({"--chunk-frames", "1000"}));
  farm.start();
  const std::string id = farm.submit(smallVideo(60));  // 600 frames in one task
  const std::string session = runningSession(farm, "1/0", 120);
  ASSERT_FALSE(session.empty()) << farm.schedulerLog();
  const std::string job = allocationOf(farm, session);
  ASSERT_FALSE(job.empty()) << farm.schedulerLog();
  ASSERT_EQ(farm.client({"cancel", id}).exitCode, 0);
  EXPECT_TRUE(waitForSlurmJob(job, 30)) << "the cancelled task's allocation still runs";
  EXPECT_TRUE(eventually([&] { return ranksOf(session).empty(); }, 15));
  EXPECT_TRUE(eventually([&] { return !fs::exists(farm.jobFolder(id)); }, 15));
  EXPECT_EQ(farm.client({"watch", id}).exitCode, 3);
}

// --session-memory under Slurm holds before an allocation is asked for: a
// session that does not fit beside an idle one on the node evicts it first
// (the log says which and why), and its allocation is asked for once the
// evicted one has left the queue (--ranks 3: the sessions may hold 3 ranks of
// the node's 2 CPUs, so no rank count ends one). The first job's session has 1 rank and the
// second's 2 (another shape, so the first cannot take the second's task). A
// new session is charged its ranks x (--session-hold 512 MiB + a rank's start,
// about 75 MiB, learnt from the first) + 32 MiB for srun: the 2-rank one about 1.2 GiB, which
// fits the budget of 1300 MiB alone but not beside the idle one, charged what
// it used (a 256^3 volume: over 100 MiB).
TEST(SlurmSessions, TheMemoryBudgetEvictsBeforeTheAllocationIsAskedFor) {
  REQUIRE_SLURM();
  Farm farm("slurm-sessions-budget",
            slurmSessionArgs({"--ranks", "3", "--session-memory", "1300M", "--session-hold", "512M", "--session-idle", "120"}));
  farm.start();
  std::string first = smallImage("first"), second = smallImage("second");
  first.replace(first.find("resolution=\"24\""), 15, "resolution=\"256\"");
  const std::string a = farm.submit(first, {"--ranks", "1"});
  ASSERT_EQ(farm.client({"watch", a}).exitCode, 0) << farm.schedulerLog();
  const std::string b = farm.submit(second, {"--ranks", "2"});
  ASSERT_EQ(farm.client({"watch", b}).exitCode, 0) << farm.schedulerLog();
  const auto started = sessionsStarted(farm);
  ASSERT_EQ(started.size(), 2u) << farm.schedulerLog();
  const std::string log = farm.schedulerLog();
  const std::regex evicted("session " + started[0] + " \\(1 ranks, 1 tasks, [^)]*\\): evicted for a session of [^ ]+: [^ ]+ "
                           "would hold [0-9]+ MiB of its budget of 1300 MiB");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, evicted)) << log;
  const size_t secondStarted = log.find("session " + started[1] + ": started");
  ASSERT_NE(secondStarted, std::string::npos) << log;
  EXPECT_LT(size_t(m.position(0)), secondStarted) << "evicted before the new session was started";
  // Slurm's record: the evicted allocation ended before the new one was submitted (scontrol's times, to the second).
  const std::string jobA = allocationOf(farm, started[0]), jobB = allocationOf(farm, started[1]);
  ASSERT_FALSE(jobA.empty() || jobB.empty()) << log;
  EXPECT_TRUE(waitForSlurmJob(jobA, 10));
  const std::string endA = scontrolField(jobA, "EndTime"), submitB = scontrolField(jobB, "SubmitTime");
  ASSERT_FALSE(endA.empty() || submitB.empty());
  EXPECT_LE(endA, submitB) << "the first allocation ended at " << endA << ", the second was asked for at " << submitB;
  // What a rank of the second costs at its start is learnt per rank, once Slurm has said where its 2 ranks run
  // (its first beat may come before that): learnt as its node's whole figure, a rank was charged twice what it
  // costs, the second session alone 2 x (512 + 150) + 32 MiB, past the budget, and it was evicted once idle.
  const std::string after = farm.schedulerLog();
  const std::regex start("session " + started[1] + ": a rank costs ([0-9]+) MiB at a session's start \\(([0-9]+) MiB on "
                         "a node of 2 of its ranks\\)");
  ASSERT_TRUE(std::regex_search(after, m, start)) << after;
  EXPECT_LE(std::abs(2 * std::stoi(m[1]) - std::stoi(m[2])), 1) << m[0];
  // Nothing is evicted after placement ("evicted as NODE's sessions use ..."): the old rule evicted the first so.
  EXPECT_EQ(after.find("): evicted as "), std::string::npos) << "a session was evicted after placement:\n" << after;
}
