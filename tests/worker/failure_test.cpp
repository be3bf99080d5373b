// A rank that fails mid-frame ends the whole job quickly, with a non-zero exit,
// a log line naming the rank, and no file under the output name.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace fs = std::filesystem;

namespace {

struct RunResult {
  bool exited = false;  // false: timed out (and was killed)
  int status = 0;       // exit code, or 128 + signal
  double seconds = 0;
  std::string log;
};

RunResult runJob(int np, const std::string& mode, const std::string& output, double timeoutSeconds) {
  const std::string logPath = output + ".log";
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);  // own process group, so a timeout can kill mpirun and its ranks
    FILE* log = std::fopen(logPath.c_str(), "w");
    dup2(fileno(log), 1);
    dup2(fileno(log), 2);
    setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    setenv("OMPI_MCA_rmaps_base_oversubscribe", "1", 1);
    const std::string n = std::to_string(np);
    execl(MPIEXEC, MPIEXEC, "--allow-run-as-root", "--oversubscribe", "-np", n.c_str(), FAILING_RANK_EXE,
          mode.c_str(), output.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  RunResult r;
  int status = 0;
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (done == pid) {
      r.exited = true;
      r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      break;
    }
    if (r.seconds > timeoutSeconds) {
      kill(-pid, SIGKILL);
      waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::ifstream in(logPath);
  std::stringstream ss;
  ss << in.rdbuf();
  r.log = ss.str();
  return r;
}

std::string outputPath(const std::string& name) {
  const fs::path dir = fs::path(VOLFARM_BINARY_DIR) / "tests" / "worker" / "failure_outputs";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  fs::remove(p);
  return p.string();
}

}  // namespace

TEST(RankFailure, HealthyJobCommitsItsOutput) {
  const std::string out = outputPath("ok.out");
  const RunResult r = runJob(3, "ok", out, 30);
  EXPECT_TRUE(r.exited) << r.log;
  EXPECT_EQ(r.status, 0) << r.log;
  EXPECT_TRUE(fs::exists(out));
}

TEST(RankFailure, ExceptionAbortsTheJobAndNamesTheRank) {
  for (int np : {2, 3}) {
    const std::string out = outputPath("throw" + std::to_string(np) + ".out");
    const RunResult r = runJob(np, "throw", out, 20);
    EXPECT_TRUE(r.exited) << "hung: " << r.log;
    EXPECT_NE(r.status, 0) << r.log;
    EXPECT_LT(r.seconds, 10.0) << r.log;
    const std::string line = "rank " + std::to_string(np - 1) + " failed: simulated failure in frame 0";
    EXPECT_NE(r.log.find(line), std::string::npos) << r.log;
    EXPECT_FALSE(fs::exists(out)) << "no output under the output name";
  }
}

TEST(RankFailure, OutOfMemoryAbortsTheJobAndNamesTheRank) {
  const std::string out = outputPath("oom.out");
  const RunResult r = runJob(3, "oom", out, 20);
  EXPECT_TRUE(r.exited) << "hung: " << r.log;
  EXPECT_NE(r.status, 0) << r.log;
  EXPECT_LT(r.seconds, 10.0) << r.log;
  EXPECT_NE(r.log.find("rank 2 failed: "), std::string::npos) << r.log;
  EXPECT_NE(r.log.find("bad_alloc"), std::string::npos) << r.log;
  EXPECT_FALSE(fs::exists(out));
}

TEST(RankFailure, KilledRankEndsTheJob) {
  const std::string out = outputPath("sigkill.out");
  const RunResult r = runJob(3, "sigkill", out, 20);
  EXPECT_TRUE(r.exited) << "hung: " << r.log;
  EXPECT_NE(r.status, 0) << r.log;
  EXPECT_LT(r.seconds, 10.0) << r.log;
  // mpirun names the dead process: "... process rank 2 ... exited on signal 9 (Killed)".
  EXPECT_NE(r.log.find("rank 2"), std::string::npos) << r.log;
  EXPECT_FALSE(fs::exists(out));
}
