// Processes in sessions of their own: every process a task starts is found
// by its session and ended with it, none left behind; a pid with its start
// time names one process; the local launcher reports how a launch ended.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "scheduler/local_launcher.h"
#include "scheduler/process_session.h"

using namespace scheduler;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("volfarm-session-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

// Polls until `done` or the seconds pass.
template <class F>
bool eventually(F done, double seconds = 10) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

LaunchPoll pollOf(LocalLauncher& l, const std::string& id) { return l.poll({id}).at(id); }

}  // namespace

TEST(ProcessSession, KillingASessionEndsEveryProcessInIt) {
  // A shell that starts two sleepers in process groups of their own, as mpirun does with ranks.
  SpawnRequest r;
  r.argv = {"bash", "-c", "set -m; sleep 60 & sleep 60 & wait"};
  r.logPath = scratch("tree.log").string();
  const pid_t sid = spawnSession(r);
  ASSERT_TRUE(eventually([&] { return sessionMembers(sid).size() == 3; })) << sessionMembers(sid).size();
  signalSession(sid, SIGKILL);
  EXPECT_TRUE(eventually([&] { return sessionMembers(sid).empty(); }));
}

TEST(ProcessSession, LaunchesReportTheirExitAndTheLog) {
  LocalLauncher launcher;
  LaunchSpec spec;
  spec.mpi = false;
  spec.argv = {"bash", "-c", "echo to the log; exit 7"};
  spec.logPath = scratch("exit.log").string();
  const std::string id = launcher.launch(spec);
  ASSERT_TRUE(eventually([&] { return pollOf(launcher, id).status == LaunchStatus::Exited; }));
  EXPECT_EQ(pollOf(launcher, id).exitCode, 7);
  EXPECT_EQ(tailOfFile(spec.logPath, 1), "to the log");

  spec.argv = {"sleep", "60"};
  const std::string sleeper = launcher.launch(spec);
  EXPECT_EQ(pollOf(launcher, sleeper).status, LaunchStatus::Running);
  launcher.stop(sleeper);
  ASSERT_TRUE(eventually([&] { return pollOf(launcher, sleeper).status == LaunchStatus::Exited; }));
  EXPECT_EQ(pollOf(launcher, sleeper).exitCode, 128 + SIGTERM);

  spec.argv = {"/no/such/program"};
  EXPECT_THROW(launcher.launch(spec), std::runtime_error);
}

TEST(ProcessSession, ALauncherFollowsALaunchItDidNotStart) {
  // As after a restart: the launch id alone finds the process again. This
  // sleeper is not our child (its shell ended; init adopted it).
  const CommandResult started = runCommand({"bash", "-c", "setsid sleep 60 > /dev/null 2>&1 < /dev/null & echo $!"}, 10);
  const pid_t pid = pid_t(std::stol(started.output));
  ASSERT_TRUE(eventually([&] { return sessionMembers(pid).size() == 1; }));  // setsid done
  const std::string id = "local:" + std::to_string(pid) + ":" + std::to_string(processStartTime(pid));
  LocalLauncher launcher;
  EXPECT_EQ(pollOf(launcher, id).status, LaunchStatus::Running);
  launcher.kill(id);
  ASSERT_TRUE(eventually([&] { return pollOf(launcher, id).status != LaunchStatus::Running; }));
  EXPECT_EQ(pollOf(launcher, id).status, LaunchStatus::Gone);  // not our child: the exit code is unknown
  const std::string stale = "local:" + std::to_string(::getpid()) + ":1";  // our pid, another start time
  EXPECT_NE(pollOf(launcher, stale).status, LaunchStatus::Running);
}

TEST(ProcessSession, CommandsAreBoundedInTime) {
  const CommandResult ok = runCommand({"bash", "-c", "echo hi; exit 3"}, 10);
  EXPECT_EQ(ok.exitCode, 3);
  EXPECT_EQ(ok.output, "hi\n");
  const auto start = std::chrono::steady_clock::now();
  const CommandResult slow = runCommand({"sleep", "30"}, 0.5);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10);
  EXPECT_EQ(slow.exitCode, 128 + SIGKILL);
}
