// Warm sessions through the whole front door (farm-scheduler --sessions,
// farm-client, farm-render --serve under mpirun): a job's tasks share one
// session; idle sessions end; a session killed or silent mid-task costs
// that task one retry, in a fresh session; a killed scheduler finds its
// sessions again, and sessions whose scheduler is gone end by themselves.
#include <gtest/gtest.h>
#include <signal.h>

#include <regex>

#include "farm/image/image.h"
#include "tests/scheduler/farm_harness.h"
#include "tests/scheduler/front_door_jobs.h"
#include "tests/scheduler/reference_run.h"
#include "tests/scheduler/session_probes.h"

using namespace farmtest;


TEST(Sessions, AJobsTasksShareOneSessionAndItsLoadedSteps) {
  Farm farm("sessions-share", {"--sessions"});
  farm.start({"--chunk-frames", "10"});
  const std::string xml = smallVideo();  // 30 frames: 3 render tasks + assembly
  const std::string id = farm.submit(xml);
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  const auto started = sessionsStarted(farm);
  ASSERT_EQ(started.size(), 1u) << farm.schedulerLog();
  for (const auto& [task, n] : attemptsPerTask(farm.dir / "queue.sqlite", std::stoi(id))) EXPECT_EQ(n, 1) << task;
  // The third chunk (steps 1 and 2) loaded no time step: the session held them from the second.
  const fs::path logFile = farm.dir / "out" / "sessions" / ("session-" + started[0] + ".log");
  const std::regex third("task 1/2#1 ended \\(exit code 0\\) in [0-9.]+ s; rank 0's steps: [1-9][0-9]* held, 0 loaded");
  EXPECT_TRUE(eventually([&] { return std::regex_search(readFile(logFile), third); }, 10)) << readFile(logFile);
  const std::string log = readFile(logFile);
  EXPECT_NE(log.find("task 1/0#1 ended (exit code 0)"), std::string::npos) << log;
  EXPECT_NE(log.find("task 1/1#1 ended (exit code 0)"), std::string::npos) << log;
  // Each task's log is its own, as with cold launches.
  EXPECT_NE(readFile(farm.jobFolder(id) / "tasks" / "task-1.log").find("render statistics"), std::string::npos);
  expectSingleRunsFrames(farm, id, xml, 30);
}

// On a host list (--hosts) the dispatcher adds the slots a task holds to its
// launch id ("@localhost:2"); the session's task is found by it all the same
// (it was not: every attempt was taken for a session of an earlier scheduler
// and failed "without its output").
TEST(Sessions, TasksOnAHostListRunInASession) {
  Farm farm("sessions-hosts", {"--sessions", "--hosts", "localhost:2"});
  farm.start({"--chunk-frames", "10"});
  const std::string xml = smallVideo();  // 30 frames: 3 render tasks + assembly
  const std::string id = farm.submit(xml);
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  EXPECT_EQ(sessionsStarted(farm).size(), 1u) << farm.schedulerLog();
  for (const auto& [task, n] : attemptsPerTask(farm.dir / "queue.sqlite", std::stoi(id))) EXPECT_EQ(n, 1) << task;
  EXPECT_NE(farm.schedulerLog().find("@localhost:2 on 2 rank(s) on localhost:2"), std::string::npos) << farm.schedulerLog();
  expectSingleRunsFrames(farm, id, xml, 30);
}

TEST(Sessions, AnIdleSessionEndsAfterSessionIdle) {
  Farm farm("sessions-idle", {"--sessions", "--session-idle", "1"});
  farm.start();
  const std::string id = farm.submit(smallImage());
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  const auto started = sessionsStarted(farm);
  ASSERT_EQ(started.size(), 1u);
  EXPECT_TRUE(eventually([&] { return ranksOf(started[0]).empty(); }, 15)) << farm.schedulerLog();
  EXPECT_NE(farm.schedulerLog().find("session " + started[0] + " (2 ranks, 1 tasks): idle for"), std::string::npos)
      << farm.schedulerLog();
  EXPECT_TRUE(eventually([&] { return !fs::exists(farm.dir / "out" / "sessions" / ("session-" + started[0] + ".launch")); }, 5));
  // The next job starts a session again.
  const std::string next = farm.submit(smallImage("again"));
  ASSERT_EQ(farm.client({"watch", next}).exitCode, 0) << farm.schedulerLog();
  EXPECT_EQ(sessionsStarted(farm).size(), 2u);
}

TEST(Sessions, NoSessionsLaunchesEveryTaskByItself) {
  Farm farm("sessions-off", {"--no-sessions"});
  farm.start({"--chunk-frames", "10"});
  const std::string xml = smallVideo();
  const std::string id = farm.submit(xml);
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  EXPECT_TRUE(sessionsStarted(farm).empty());
  EXPECT_FALSE(fs::exists(farm.dir / "out" / "sessions"));
  expectSingleRunsFrames(farm, id, xml, 30);
}

TEST(SessionFaults, ASessionKilledMidTaskRetriesItsTaskInAFreshSession) {
  Farm farm("sessions-kill", {"--sessions"});
  farm.start({"--chunk-frames", "20"});
  const std::string xml = smallVideo(6, "tour", 96, 64);  // 60 frames: 3 tasks
  const std::string id = farm.submit(xml);
  const std::string session = runningSession(farm, "1/1", 120);
  ASSERT_FALSE(session.empty()) << farm.status(id) << farm.schedulerLog();
  std::vector<pid_t> ranks = ranksOf(session);
  for (pid_t p : ranks) kill(p, SIGSTOP);  // caught mid-task whatever the machine's speed
  kill(ranks.back(), SIGKILL);             // one rank of the session dies
  kill(ranks.front(), SIGCONT);
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  const auto n = attemptsPerTask(farm.dir / "queue.sqlite", std::stoi(id));
  EXPECT_EQ(n.at(1), 2) << farm.status(id);
  EXPECT_EQ(n.at(0), 1);
  EXPECT_EQ(n.at(2), 1);
  EXPECT_EQ(sessionsStarted(farm).size(), 2u) << "the retry ran in a fresh session";
  EXPECT_TRUE(eventually([&] { return ranksOf(session).empty(); }, 10)) << "the killed session's ranks are gone";
  expectSingleRunsFrames(farm, id, xml, 60);
}

TEST(SessionFaults, ASilentSessionIsKilledAndReplaced) {
  Farm farm("sessions-silent", {"--sessions", "--heartbeat", "0.5", "--heartbeat-timeout", "3"});
  farm.start({"--chunk-frames", "100"});
  const std::string id = farm.submit(smallVideo(2));
  const std::string session = runningSession(farm, "1/0", 120);
  ASSERT_FALSE(session.empty()) << farm.schedulerLog();
  const std::vector<pid_t> ranks = ranksOf(session);
  for (pid_t p : ranks) kill(p, SIGSTOP);  // alive, but silent
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  EXPECT_NE(farm.schedulerLog().find("no heartbeat for 3 s"), std::string::npos);
  EXPECT_TRUE(eventually([&] { return ranksOf(session).empty(); }, 10)) << "the silent session was killed";
  const auto started = sessionsStarted(farm);
  ASSERT_EQ(started.size(), 2u);
  // An idle session that falls silent is killed too.
  for (pid_t p : ranksOf(started[1])) kill(p, SIGSTOP);
  EXPECT_TRUE(eventually([&] { return ranksOf(started[1]).empty(); }, 20)) << farm.schedulerLog();
  EXPECT_NE(farm.schedulerLog().find("session " + started[1] + ": silent for"), std::string::npos);
  const std::string next = farm.submit(smallVideo(1, "next"));
  ASSERT_EQ(farm.client({"watch", next}).exitCode, 0) << farm.schedulerLog();
  EXPECT_EQ(sessionsStarted(farm).size(), 3u);
}

TEST(SessionFaults, AKilledSchedulerFindsItsSessionsAgainAndOrphansEndThemselves) {
  Farm farm("sessions-restart", {"--sessions"});
  farm.start({"--chunk-frames", "20"});
  const std::string xml = smallVideo(6, "tour", 96, 64);  // 60 frames: 3 tasks
  const std::string id = farm.submit(xml);
  const std::string session = runningSession(farm, "1/0", 120);
  ASSERT_FALSE(session.empty()) << farm.schedulerLog();
  std::vector<pid_t> ranks = ranksOf(session);
  for (pid_t p : ranks) kill(p, SIGSTOP);  // held mid-task over the restart
  farm.kill9();
  farm.start({"--chunk-frames", "20"});  // same port, database and folders
  for (pid_t p : ranks) kill(p, SIGCONT);
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0) << farm.schedulerLog();
  EXPECT_NE(farm.schedulerLog().find("session " + session + " of an earlier scheduler found again (busy, task 1/0#1)"),
            std::string::npos)
      << farm.schedulerLog();
  for (const auto& [task, n] : attemptsPerTask(farm.dir / "queue.sqlite", std::stoi(id)))
    EXPECT_EQ(n, 1) << "task " << task << ": the running task was followed again, not run again";
  EXPECT_EQ(sessionsStarted(farm).size(), 1u) << "the found session took the job's other tasks";
  expectSingleRunsFrames(farm, id, xml, 60);
  // With its scheduler gone for good, an idle session ends by itself (--session-orphan: 10 s here).
  ASSERT_EQ(ranksOf(session).size(), 2u);
  farm.kill9();
  EXPECT_TRUE(eventually([&] { return ranksOf(session).empty(); }, 25)) << "a session was left running unknown";
}

TEST(SessionFaults, CancelEndsTheTaskWithItsSessionAndTheNextJobStartsAnother) {
  Farm farm("sessions-cancel", {"--sessions"});
  farm.start({"--chunk-frames", "100"});
  const std::string id = farm.submit(smallVideo(30));  // 300 frames: a long first task
  const std::string session = runningSession(farm, "1/0", 120);
  ASSERT_FALSE(session.empty()) << farm.schedulerLog();
  ASSERT_EQ(farm.client({"cancel", id}).exitCode, 0);
  EXPECT_TRUE(eventually([&] { return ranksOf(session).empty(); }, 20)) << "the session's ranks still run";
  EXPECT_TRUE(eventually([&] { return !fs::exists(farm.jobFolder(id)); }, 10)) << "the job's folder is left";
  EXPECT_EQ(farm.client({"watch", id}).exitCode, 3);
  const std::string next = farm.submit(smallVideo(1, "next"));  // the same dataset: a session of its own again
  ASSERT_EQ(farm.client({"watch", next}).exitCode, 0) << farm.schedulerLog();
  EXPECT_EQ(sessionsStarted(farm).size(), 2u);
}
