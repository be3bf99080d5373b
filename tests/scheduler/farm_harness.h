// A whole farm on loopback for tests and benchmarks: fresh keys (a server
// pair, allowed clients "alice" and "bob", and an unknown "mallory"), a data
// root, and a real farm-scheduler process on a port it picks itself ('*'),
// stopped by the harness (and by --stop-after if the harness itself dies).
// farm-client runs as a real process too. Every process a test leaves behind
// (found by the farm's folder in its command line) is killed at the end.
#pragma once

#include <fcntl.h>
#include <dirent.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace farmtest {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

inline double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The build tree whose programs run; VOLFARM_PROGRAMS_DIR names another
// (a benchmark's "before" build, run by the same benchmark binary).
inline const std::string& binaryDir() {
  static const std::string dir = std::getenv("VOLFARM_PROGRAMS_DIR") ? std::getenv("VOLFARM_PROGRAMS_DIR") : VOLFARM_BINARY_DIR;
  return dir;
}
inline std::string program(const std::string& relative) { return binaryDir() + "/" + relative; }

struct Outcome {
  int exitCode = -1;  // 128 + signal when killed
  std::string out, err;
  double seconds = 0;
};

inline void setMpiEnvironment() {
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  setenv("OMPI_MCA_rmaps_base_oversubscribe", "1", 1);
}

// Runs a program to its end (killed after `timeout`), capturing both streams.
inline Outcome run(const std::vector<std::string>& argv, double timeout = 120) {
  setMpiEnvironment();
  int out[2], err[2];
  if (pipe(out) != 0 || pipe(err) != 0) throw std::runtime_error("pipe");
  const auto start = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    dup2(out[1], 1);
    dup2(err[1], 2);
    close(out[0]), close(err[0]), close(out[1]), close(err[1]);
    std::vector<char*> a;
    for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execvp(a[0], a.data());
    _exit(127);
  }
  close(out[1]);
  close(err[1]);
  Outcome r;
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  int open = 2;
  char buf[4096];
  while (open > 0) {
    const double left = timeout - since(start);
    if (left <= 0) {
      kill(-pid, SIGKILL);
      r.err += "\n[killed by the test after " + std::to_string(timeout) + " s]";
      break;
    }
    if (poll(fds, 2, int(std::min(left, 1.0) * 1000)) <= 0) continue;
    for (pollfd& f : fds) {
      if (f.fd < 0 || !(f.revents & (POLLIN | POLLHUP))) continue;
      const ssize_t n = read(f.fd, buf, sizeof buf);
      if (n <= 0) {
        close(f.fd);
        f.fd = -1;
        --open;
      } else {
        (&f == &fds[0] ? r.out : r.err).append(buf, size_t(n));
      }
    }
  }
  for (pollfd& f : fds)
    if (f.fd >= 0) close(f.fd);
  int status = 0;
  waitpid(pid, &status, 0);
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.seconds = since(start);
  return r;
}

// A background process writing both streams to a log file.
class Background {
 public:
  Background() = default;
  Background(const std::vector<std::string>& argv, const std::string& log) {
    setMpiEnvironment();
    pid_ = fork();
    if (pid_ == 0) {
      setpgid(0, 0);
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> a;
      for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
      a.push_back(nullptr);
      execvp(a[0], a.data());
      _exit(127);
    }
  }
  Background(Background&& o) noexcept
      : pid_(std::exchange(o.pid_, 0)), done_(o.done_), status_(o.status_) {}
  Background& operator=(Background&& o) noexcept {
    std::swap(pid_, o.pid_);
    std::swap(done_, o.done_);
    std::swap(status_, o.status_);
    return *this;
  }
  ~Background() {
    if (pid_ > 0 && running()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  pid_t pid() const { return pid_; }
  bool running() {
    if (pid_ <= 0 || done_) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      done_ = true;
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return false;
    }
    return true;
  }
  void signal(int s) { kill(pid_, s); }
  // Waits for the end; the exit code, or -1 on timeout.
  int wait(double seconds) {
    const auto start = Clock::now();
    while (running() && since(start) < seconds) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return running() ? -1 : status_;
  }

 private:
  pid_t pid_ = 0;
  bool done_ = false;
  int status_ = -1;
};

// Polls `done` until it holds or `seconds` pass.
template <class F>
bool eventually(F done, double seconds) {
  const auto start = Clock::now();
  while (since(start) < seconds) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return done();
}

// /proc/<pid>/<entry>, or "" once the process is gone (an ifstream throws
// from its read when the process exits under it).
inline std::string readProcFile(long pid, const char* entry) {
  const std::string path = "/proc/" + std::to_string(pid) + "/" + entry;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return {};
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) out.append(buf, size_t(n));
  ::close(fd);
  return out;
}

// Processes whose command line holds `text` and every one of `andAlso`
// (and is not a zombie). Tests run side by side: a test that signals
// processes names its own farm's folder among the texts.
inline std::vector<pid_t> processesMentioning(const std::string& text, const std::vector<std::string>& andAlso = {}) {
  std::vector<pid_t> found;
  DIR* proc = opendir("/proc");
  if (!proc) return found;
  while (const dirent* e = readdir(proc)) {
    char* end = nullptr;
    const long pid = std::strtol(e->d_name, &end, 10);
    if (pid <= 0 || *end || pid == getpid()) continue;
    const std::string statLine = readProcFile(pid, "stat");
    const size_t close = statLine.rfind(')');
    if (close == std::string::npos || close + 2 >= statLine.size() || statLine[close + 2] == 'Z') continue;
    std::string cmd = readProcFile(pid, "cmdline");
    for (char& c : cmd)
      if (c == 0) c = ' ';
    bool all = cmd.find(text) != std::string::npos;
    for (const std::string& t : andAlso) all = all && cmd.find(t) != std::string::npos;
    if (all) found.push_back(pid_t(pid));
  }
  closedir(proc);
  return found;
}

// The summed resident set of the processes whose command line holds `text`
// (warm sessions: their endpoint), sampled every 20 ms on a thread: the node's
// memory that the session budget governs, at its peak.
class MemoryProbe {
 public:
  explicit MemoryProbe(std::string text) : text_(std::move(text)), thread_([this] { run(); }) {}
  ~MemoryProbe() {
    stop_ = true;
    thread_.join();
  }
  uint64_t peakBytes() const { return peak_; }
  static uint64_t residentBytes(pid_t pid) {
    const std::string status = readProcFile(pid, "status");
    const size_t at = status.find("VmRSS:");
    return at == std::string::npos ? 0 : std::strtoull(status.c_str() + at + 6, nullptr, 10) << 10;
  }

 private:
  void run() {
    while (!stop_) {
      uint64_t sum = 0;
      for (const pid_t p : processesMentioning(text_)) sum += residentBytes(p);
      peak_ = std::max<uint64_t>(peak_, sum);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  std::string text_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> peak_{0};
  std::thread thread_;
};

inline std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline void writeFile(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// The last word of the last line (farm-client submit prints the job id there).
// How often `what` occurs in `text` (lines of a log, say).
inline size_t countOf(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

inline std::string lastWord(const std::string& text) {
  std::string t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
  return t.substr(t.find_last_of(" \n") + 1);
}

class Farm {
 public:
  // `name` makes the folder unique; `schedulerArgs` are added to every start.
  explicit Farm(const std::string& name, std::vector<std::string> schedulerArgs = {})
      : args_(std::move(schedulerArgs)) {
    dir = fs::temp_directory_path() / ("volfarm-farm-" + name + "-" + std::to_string(getpid()));
    fs::remove_all(dir);
    dataRoot = dir / "data";
    fs::create_directories(dataRoot);
    keys = dir / "keys";
    expectOk(run({program("scheduler/farm-scheduler"), "keygen", keys.string()}), "scheduler keygen");
    for (const char* who : {"alice", "bob", "mallory"}) {
      expectOk(run({program("client/farm-client"), "keygen", (dir / who).string()}), "client keygen");
      if (std::string(who) != "mallory") fs::copy_file(dir / who / "client.pub", keys / "clients" / (std::string(who) + ".pub"));
    }
  }
  ~Farm() {
    stop();
    for (int round = 0; round < 3; ++round) {
      const std::vector<pid_t> left = processesMentioning(dir.string());
      if (left.empty()) break;
      for (pid_t p : left) kill(p, SIGKILL);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    if (!getenv("VOLFARM_KEEP_TEST_FARM")) fs::remove_all(dir);
  }

  // Starts farm-scheduler; `port` "" picks one (later starts reuse it).
  void start(const std::vector<std::string>& extra = {}) {
    const fs::path endpointFile = dir / "endpoint";
    fs::remove(endpointFile);
    std::vector<std::string> argv = {program("scheduler/farm-scheduler"),
                                     "--listen", endpoint.empty() ? "tcp://127.0.0.1:*" : endpoint,
                                     "--endpoint-file", endpointFile.string(),
                                     "--db", (dir / "queue.sqlite").string(),
                                     "--data-root", dataRoot.string(),
                                     "--output-root", (dir / "out").string(),
                                     "--keys", keys.string(),
                                     "--ranks", "2", "--threads-per-rank", "1",
                                     "--stop-after", "600", "--log-level", "debug"};
    // The front door's tests run the cold path (one launch per task) unless
    // VOLFARM_TEST_SESSIONS is set; the tests of warm sessions ask with --sessions.
    if (!getenv("VOLFARM_TEST_SESSIONS")) argv.push_back("--no-sessions");
    argv.insert(argv.end(), args_.begin(), args_.end());
    argv.insert(argv.end(), extra.begin(), extra.end());
    scheduler_ = Background(argv, (dir / "scheduler.log").string());
    if (!eventually([&] { return fs::exists(endpointFile) || !scheduler_.running(); }, 30) || !scheduler_.running())
      throw std::runtime_error("farm-scheduler did not start:\n" + schedulerLog());
    std::string e = readFile(endpointFile);
    while (!e.empty() && e.back() == '\n') e.pop_back();
    endpoint = e;
  }
  void stop() {
    if (!scheduler_.running()) return;
    scheduler_.signal(SIGTERM);
    if (scheduler_.wait(15) < 0) scheduler_.signal(SIGKILL), scheduler_.wait(5);
  }
  void kill9() {
    scheduler_.signal(SIGKILL);
    scheduler_.wait(10);
  }
  bool schedulerRunning() { return scheduler_.running(); }
  pid_t schedulerPid() const { return scheduler_.pid(); }
  std::string schedulerLog() const { return readFile(dir / "scheduler.log"); }

  // farm-client as `who` ("alice", "bob", "mallory").
  std::vector<std::string> clientArgs(const std::string& who = "alice") const {
    return {program("client/farm-client"), "--server", endpoint, "--server-key", (keys / "server.pub").string(),
            "--key", (dir / who).string(), "--timeout", "20"};
  }
  Outcome client(const std::vector<std::string>& args, const std::string& who = "alice", double timeout = 300) const {
    std::vector<std::string> argv = clientArgs(who);
    argv.insert(argv.end(), args.begin(), args.end());
    return run(argv, timeout);
  }
  // Writes a job file and submits it; returns the job id.
  std::string submit(const std::string& xml, const std::vector<std::string>& extra = {}, const std::string& who = "alice") {
    const fs::path job = dir / ("job-" + std::to_string(++jobs_) + ".xml");
    writeFile(job, xml);
    std::vector<std::string> args = {"submit", job.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const Outcome r = client(args, who);
    if (r.exitCode != 0) throw std::runtime_error("submit failed: " + r.err + r.out);
    return lastWord(r.out);
  }
  std::string status(const std::string& id) const { return client({"status", id}).out; }
  fs::path jobFolder(const std::string& id) const { return dir / "out" / id; }

  fs::path dir, dataRoot, keys;
  std::string endpoint;

 private:
  static void expectOk(const Outcome& r, const char* what) {
    if (r.exitCode != 0) throw std::runtime_error(std::string(what) + " failed: " + r.err);
  }
  std::vector<std::string> args_;
  Background scheduler_;
  int jobs_ = 0;
};

}  // namespace farmtest
