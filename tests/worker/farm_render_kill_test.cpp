// End to end: a real `mpirun -np 3 farm-render` video job loses a rank mid-job,
// (a) by SIGKILL, (b) by an exception in farm-render's own code (a time step's
// file vanishes). Either way mpirun must exit non-zero within seconds, say
// which rank failed, and leave no file under the output name.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

const char* const kFarmRender = VOLFARM_BINARY_DIR "/worker/farm-render";
const char* const kFarmConvert = VOLFARM_BINARY_DIR "/tools/farm-convert";

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A child in its own process group (a timeout kills mpirun and its ranks
// together) whose stderr is read through a pipe; stdout is discarded.
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ == 0) {
      setpgid(0, 0);
      const int devnull = open("/dev/null", O_WRONLY);
      dup2(devnull, 1);
      dup2(fds[1], 2);
      close(fds[0]);
      close(fds[1]);
      setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
      setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
      setenv("OMPI_MCA_rmaps_base_oversubscribe", "1", 1);
      std::vector<char*> args;
      for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    close(fds[1]);
    err_ = fds[0];
    fcntl(err_, F_SETFL, O_NONBLOCK);
  }
  ~Child() {
    if (!exited_) {
      kill(-pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
    close(err_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  bool exited() const { return exited_; }
  int status() const { return status_; }  // exit code, or 128 + signal
  const std::string& stderrText() const { return stderr_; }

  // Reads what stderr has and reaps the child if it ended; true once it has.
  bool poll() {
    drain(0);
    if (exited_) return true;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) != pid_) return false;
    exited_ = true;
    status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    drain(500);  // the last lines: ranks or orphans may hold the pipe a little longer
    return true;
  }
  // Waits up to `seconds` for the child to end; on timeout kills the group.
  bool waitFor(double seconds) {
    const auto start = Clock::now();
    while (!poll()) {
      if (since(start) > seconds) {
        kill(-pid_, SIGKILL);
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return true;
  }

 private:
  void drain(int timeoutMs) {
    const auto start = Clock::now();
    char buf[4096];
    for (;;) {
      pollfd p{err_, POLLIN, 0};
      const int left = timeoutMs - int(since(start) * 1000);
      if (::poll(&p, 1, std::max(0, left)) <= 0) return;
      const ssize_t n = read(err_, buf, sizeof buf);
      if (n <= 0) return;  // EOF or nothing
      stderr_.append(buf, size_t(n));
    }
  }

  pid_t pid_ = -1;
  int err_ = -1;
  bool exited_ = false;
  int status_ = 0;
  std::string stderr_;
};

struct Proc {
  pid_t pid = 0, ppid = 0;
  std::string comm;
};

// All processes, from /proc/<pid>/stat ("pid (comm) state ppid ...").
std::vector<Proc> processes() {
  std::vector<Proc> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "stat");
    std::string line;
    if (!std::getline(in, line)) continue;
    const size_t open = line.find('('), close = line.rfind(')');  // comm may hold spaces or ')'
    if (open == std::string::npos || close == std::string::npos) continue;
    Proc p;
    p.pid = std::stoi(line.substr(0, open));
    p.comm = line.substr(open + 1, close - open - 1);
    std::istringstream rest(line.substr(close + 2));
    char state = 0;
    rest >> state >> p.ppid;
    out.push_back(p);
  }
  return out;
}

// farm-render processes below `root` (mpirun forks them, maybe through a daemon).
std::vector<pid_t> farmRenderRanks(pid_t root) {
  const std::vector<Proc> all = processes();
  std::vector<pid_t> tree{root}, ranks;
  for (size_t i = 0; i < tree.size(); ++i)
    for (const Proc& p : all)
      if (p.ppid == tree[i]) {
        tree.push_back(p.pid);
        if (p.comm == "farm-render") ranks.push_back(p.pid);
      }
  return ranks;
}

// OMPI_COMM_WORLD_RANK from the process environment; -1 if unreadable.
int worldRankOf(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/environ", std::ios::binary);
  std::string var;
  const std::string key = "OMPI_COMM_WORLD_RANK=";
  while (std::getline(in, var, '\0'))
    if (var.rfind(key, 0) == 0) return std::stoi(var.substr(key.size()));
  return -1;
}

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::path(VOLFARM_BINARY_DIR) / "tests" / "worker" / "kill_outputs" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void writeFile(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

std::vector<std::string> farmRenderCommand(const fs::path& job, const fs::path& out) {
  return {MPIEXEC, "-np", "3", "--oversubscribe", kFarmRender, job.string(), "-o", out.string()};
}

// Waits until all 3 ranks run and the encoder has opened its temporary file:
// rank 0 opens it after the collective that builds the render groups, so by
// then every rank has parsed the job and opened its dataset.
bool waitUntilRendering(Child& job, const fs::path& dir, std::vector<pid_t>& ranks, double timeout) {
  const auto start = Clock::now();
  while (since(start) < timeout) {
    if (job.poll()) return false;
    ranks = farmRenderRanks(job.pid());
    bool opened = false;
    for (const auto& e : fs::directory_iterator(dir))
      opened |= e.path().filename().string().rfind(".out.partial-", 0) == 0;
    if (ranks.size() == 3 && opened) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// Anything the failed job left in its folder besides its inputs (for the log).
std::string leftovers(const fs::path& dir) {
  std::string s;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(".out", 0) == 0 || n.rfind("out", 0) == 0) s += " " + n;
  }
  return s.empty() ? " none" : s;
}

// 300 frames, 160x120, data-parallel over all 3 ranks: every rank is needed
// for every frame, and the job runs for several seconds.
const char* const kKillJob = R"(<?xml version="1.0" encoding="UTF-8"?>
<job kind="video" name="kill-test">
  <dataset source="gen:marschner-lobb" resolution="64"/>
  <quality step="0.5" early-termination="0.999" interpolation="trilinear"/>
  <effects shading="phong"/>
  <transfer curves="6" sigma="0.04"/>
  <compositing group-size="3"/>
  <video width="160" height="120" fps="25" duration="12" bitrate="1M" codec="h264" container="mkv"/>
  <keyframe azimuth="0" zenith="60" zoom="1"><range index="3" alpha="0.4"/></keyframe>
  <keyframe azimuth="350" zenith="80" zoom="1.2"><range index="4" alpha="0.6"/></keyframe>
</job>
)";

}  // namespace

TEST(FarmRenderKill, SigkilledRankEndsTheJobWithinSeconds) {
  const fs::path dir = freshDir("sigkill");
  writeFile(dir / "job.xml", kKillJob);
  const fs::path out = dir / "out.mkv";
  Child job(farmRenderCommand(dir / "job.xml", out));

  std::vector<pid_t> ranks;
  ASSERT_TRUE(waitUntilRendering(job, dir, ranks, 60)) << "job never started rendering:\n" << job.stderrText();
  // Let the first frames finish, so the kill lands mid-job.
  const auto started = Clock::now();
  while (since(started) < 1.5 && !job.poll()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_FALSE(job.exited()) << "the job ended before the kill; make it longer:\n" << job.stderrText();

  // The victim: the highest world rank (never rank 0, which encodes).
  pid_t victim = 0;
  int victimRank = -1;
  for (pid_t p : ranks) {
    const int r = worldRankOf(p);
    if (r > victimRank || (r == victimRank && p > victim)) victim = p, victimRank = r;
  }
  ASSERT_GT(victimRank, 0) << "no rank with OMPI_COMM_WORLD_RANK > 0 among the farm-render processes";
  const auto killed = Clock::now();
  ASSERT_EQ(kill(victim, SIGKILL), 0);

  const bool ended = job.waitFor(20);
  const double seconds = since(killed);
  std::printf("killed world rank %d (pid %d); mpirun exited %.2f s later with status %d; left in %s:%s\n",
              victimRank, int(victim), seconds, job.status(), dir.c_str(), leftovers(dir).c_str());
  std::printf("mpirun stderr:\n%s", job.stderrText().c_str());
  ASSERT_TRUE(ended) << "hung after the kill:\n" << job.stderrText();
  EXPECT_NE(job.status(), 0) << job.stderrText();
  EXPECT_LT(seconds, 10.0) << job.stderrText();
  // OpenMPI: "mpirun noticed that process rank 2 with PID ... exited on signal 9 (Killed)."
  const std::string& log = job.stderrText();
  EXPECT_NE(log.find("rank " + std::to_string(victimRank)), std::string::npos) << log;
  EXPECT_NE(log.find("signal 9"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out)) << "a killed job must leave no file under the output name";
}

namespace {

// A smooth blob, 32^3 float32, for farm-convert to turn into a .vdb.
void writeBlob(const fs::path& p) {
  const int n = 32;
  std::vector<float> v(size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const float dx = x - 15.5f, dy = y - 15.5f, dz = z - 15.5f;
        v[(size_t(z) * n + y) * n + x] = std::max(0.0f, 1.0f - (dx * dx + dy * dy + dz * dz) / 250.0f);
      }
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 4));
}

// Two time steps; step 0 is held for the first 2.5 s (~60 frames), so step 1
// is first loaded after the test has deleted its file, and well before the end.
// Without prefetch: it would load step 1 beside the first frame, before the
// test deletes it (a prefetch that fails: Prefetch.ANextStepThatFailsToLoad...).
const char* const kVdbJob = R"(<?xml version="1.0" encoding="UTF-8"?>
<job kind="video" name="missing-step">
  <dataset source="vdb" path="step0.vdb;step1.vdb" prefetch="false"/>
  <quality step="0.25" early-termination="0.999" interpolation="trilinear"/>
  <effects shading="phong" time-blend="false"/>
  <transfer curves="6" sigma="0.04"/>
  <compositing group-size="3"/>
  <video width="160" height="120" fps="25" duration="12" bitrate="1M" codec="h264" container="mkv"/>
  <keyframe azimuth="0" zenith="60" zoom="1" time="0" hold="2" transition="1"><range index="3" alpha="0.4"/></keyframe>
  <keyframe azimuth="40" zenith="70" zoom="1" time="1"><range index="3" alpha="0.4"/></keyframe>
</job>
)";

}  // namespace

TEST(FarmRenderKill, MissingTimeStepFailsTheJobWithinSeconds) {
  const fs::path dir = freshDir("missing_step");
  writeBlob(dir / "blob.raw");
  for (const char* step : {"step0.vdb", "step1.vdb"}) {
    Child convert({kFarmConvert, (dir / "blob.raw").string(), "--dims", "32,32,32", "--type", "float32", "-o",
                   (dir / step).string()});
    ASSERT_TRUE(convert.waitFor(60)) << convert.stderrText();
    ASSERT_EQ(convert.status(), 0) << convert.stderrText();
  }
  writeFile(dir / "job.xml", kVdbJob);
  const fs::path out = dir / "out.mkv";
  Child job(farmRenderCommand(dir / "job.xml", out));

  std::vector<pid_t> ranks;
  ASSERT_TRUE(waitUntilRendering(job, dir, ranks, 60)) << "job never started rendering:\n" << job.stderrText();
  ASSERT_FALSE(job.poll()) << "the job ended before step 1 was deleted:\n" << job.stderrText();
  fs::remove(dir / "step1.vdb");
  const auto removed = Clock::now();

  // Time the abort from the first "rank R failed" line: when step 1 is first
  // needed depends on the machine's speed.
  Clock::time_point failedAt{};
  bool sawFailure = false;
  while (!job.poll() && since(removed) < 90) {
    if (!sawFailure && job.stderrText().find(" failed: ") != std::string::npos) failedAt = Clock::now(), sawFailure = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const bool ended = job.waitFor(0);
  if (!sawFailure) failedAt = Clock::now();
  const double seconds = since(failedAt);
  std::printf("step1.vdb deleted; first failure logged %.2f s later; mpirun exited %.2f s after that with status %d;"
              " left in %s:%s\n", std::chrono::duration<double>(failedAt - removed).count(), seconds, job.status(),
              dir.c_str(), leftovers(dir).c_str());
  std::printf("mpirun stderr:\n%s", job.stderrText().c_str());
  ASSERT_TRUE(ended) << "hung:\n" << job.stderrText();
  const std::string& log = job.stderrText();
  EXPECT_NE(job.status(), 0) << log;
  // Every rank of the group loads step 1 in the same frame; the first to fail aborts the rest.
  EXPECT_TRUE(std::regex_search(log, std::regex("rank [0-2] failed: "))) << log;
  EXPECT_LT(seconds, 10.0) << log;
  EXPECT_NE(log.find("step1.vdb"), std::string::npos) << "the error names the missing file:\n" << log;
  EXPECT_FALSE(fs::exists(out)) << "a failed job must leave no file under the output name";
}
