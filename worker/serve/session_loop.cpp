#include "worker/serve/session_loop.h"

#include <fcntl.h>
#include <mpi.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <thread>

#include "farm/core/version.h"
#include "proto/volfarm.pb.h"
#include "worker/run/render_command.h"
#include "worker/serve/held_volumes.h"
#include "worker/serve/session_channel.h"
#include "worker/serve/session_memory.h"

namespace worker {

namespace pb = volfarm::wire;

namespace {

double wallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Rank 0's control message to every rank. The other ranks wait without
// spinning a core (an idle session must cost nothing): a non-blocking
// broadcast tested every millisecond.
std::string shareFromRankZero(const std::string& mine, MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  long long size = rank == 0 ? (long long)mine.size() : 0;
  MPI_Request request;
  MPI_Ibcast(&size, 1, MPI_LONG_LONG, 0, comm, &request);
  for (int done = 0;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::string bytes = rank == 0 ? mine : std::string(size_t(size), '\0');
  MPI_Bcast(bytes.data(), int(size), MPI_CHAR, 0, comm);
  return bytes;
}

// Every rank holds the same task, or none starts it.
bool allRanksAgree(const std::string& bytes, MPI_Comm comm) {
  const unsigned long long h = std::hash<std::string>{}(bytes);
  unsigned long long lo = 0, hi = 0;
  MPI_Allreduce(&h, &lo, 1, MPI_UNSIGNED_LONG_LONG, MPI_MIN, comm);
  MPI_Allreduce(&h, &hi, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, comm);
  return lo == hi;
}

// While a task runs, this rank's stdout and stderr go to the task's log.
class LogRedirect {
 public:
  explicit LogRedirect(const std::string& path) {
    if (path.empty()) return;
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd < 0) return;
    std::fflush(stdout), std::fflush(stderr);
    savedOut_ = ::dup(1), savedErr_ = ::dup(2);
    ::dup2(fd, 1), ::dup2(fd, 2);
    ::close(fd);
  }
  ~LogRedirect() {
    if (savedOut_ < 0) return;
    std::fflush(stdout), std::fflush(stderr);
    ::dup2(savedOut_, 1), ::dup2(savedErr_, 2);
    ::close(savedOut_), ::close(savedErr_);
  }

 private:
  int savedOut_ = -1, savedErr_ = -1;
};

}  // namespace

int serveSession(const std::vector<std::string>& args) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  CLI::App app{"farm-render --serve: a warm session of farm-scheduler"};
  app.set_version_flag("--version", farm::versionLine("farm-render"));
  SessionTarget target;
  bool serve = false;
  double beatSeconds = 1, orphanSeconds = 30;
  uint64_t holdBytes = uint64_t(1) << 30;
  std::string logLevel = "info";
  int threads = 0;
  app.add_flag("--serve", serve, "run as a warm session")->required();
  app.add_option("--session-endpoint", target.endpoint, "farm-scheduler's session endpoint (tcp://HOST:PORT)")
      ->required();
  app.add_option("--session-id", target.sessionId, "the session's id, given by the scheduler")->required();
  app.add_option("--session-server-key", target.serverPublicKey, "the scheduler's CURVE public key (Z85)");
  app.add_option("--session-beat", beatSeconds, "seconds between beats while idle");
  app.add_option("--session-orphan", orphanSeconds, "end when the scheduler has not answered for this long while idle");
  app.add_option("--hold-per-rank", holdBytes, "volume bytes a rank keeps between tasks, e.g. 1G")
      ->transform(CLI::AsSizeValue(false));
  app.add_option("--log-level", logLevel, "trace|debug|info|warn|error|off");
  app.add_option("--threads", threads, "ignored: each task names its own");
  if (const auto code = parseCommandLine(app, args, rank)) return *code;
  spdlog::set_level(spdlog::level::from_str(logLevel));
  target.ranks = ranks;
  if (const char* token = std::getenv("VOLFARM_SESSION_TOKEN")) target.token = token;
  ::unsetenv("VOLFARM_SESSION_TOKEN");  // not for the tasks' eyes

  MPI_Comm control;  // the session's own collectives, apart from the tasks'
  MPI_Comm_dup(MPI_COMM_WORLD, &control);
  HeldVolumes held(holdBytes);
  PilotMemory pilots;  // the accuracy pilots of the tasks' jobs, for their later tasks (chunks)
  const VolumeProvider volumes = [&held](const farm::DatasetSpec& d) { return held.source(d); };
  std::unique_ptr<SessionChannel> channel;
  if (rank == 0) channel = std::make_unique<SessionChannel>(target);
  int tasksDone = 0;
  int rc = 0;
  uint64_t nodePeak = nodePeakMemoryBytes(control);  // started, before any task
  std::string lastTask;  // a task resent before its taking was heard runs once
  for (;;) {
    std::string mine;
    if (rank == 0) {
      double nextBeat = 0;
      for (;;) {
        const double now = wallSeconds();
        if (now >= nextBeat) {
          channel->beat("", tasksDone, held.heldBytes(), nodePeak);
          nextBeat = now + beatSeconds;
        }
        if (channel->silentSeconds() > orphanSeconds) {
          spdlog::warn("session {}: the scheduler has not answered for {:.0f} s: ending", target.sessionId,
                       channel->silentSeconds());
          pb::SessionControl end;
          end.mutable_end()->set_reason("the scheduler is gone");
          mine = end.SerializeAsString();
          rc = 4;
          break;
        }
        if (auto c = channel->receive(std::max(0.0, std::min(0.2, nextBeat - wallSeconds())))) {
          if (c->has_task() && c->task().task() == lastTask) continue;
          if (c->has_task()) channel->beat(c->task().task(), tasksDone, held.heldBytes(), nodePeak);  // taken
          mine = c->SerializeAsString();
          break;
        }
      }
    }
    const std::string bytes = shareFromRankZero(mine, control);
    if (!allRanksAgree(bytes, control)) {
      if (rank == 0) std::fprintf(stderr, "farm-render: session: the ranks do not hold the same task\n");
      MPI_Abort(MPI_COMM_WORLD, 3);
    }
    pb::SessionControl c;
    c.ParseFromString(bytes);
    if (!c.has_task()) {
      if (rank == 0) spdlog::info("session {}: ending after {} tasks: {}", target.sessionId, tasksDone, c.end().reason());
      break;
    }
    const pb::SessionTask& task = c.task();
    lastTask = task.task();
    std::vector<std::string> command = {"farm-render"};
    command.insert(command.end(), task.args().begin(), task.args().end());
    if (rank == 0) ::setenv("VOLFARM_REPORT_TOKEN", task.report_token().c_str(), 1);
    const double start = wallSeconds();
    const HeldStats before = held.stats();
    int code = 0;
    resetPeakMemory();
    {
      LogRedirect log(task.log_path());
      if (rank == 0) spdlog::info("session {}: task {} (task {} of this session)", target.sessionId, task.task(), tasksDone + 1);
      code = runRenderCommand(command, volumes, &pilots);
    }
    if (rank == 0) {
      ::unsetenv("VOLFARM_REPORT_TOKEN");
      const HeldStats after = held.stats();
      spdlog::info("session {}: task {} ended (exit code {}) in {:.2f} s; rank 0's steps: {} held, {} loaded; "
                   "{:.1f} MiB held for later tasks", target.sessionId, task.task(), code, wallSeconds() - start,
                   after.stepHits - before.stepHits, after.stepLoads - before.stepLoads, held.heldBytes() / 1048576.0);
    }
    ++tasksDone;
    nodePeak = nodePeakMemoryBytes(control);  // the task's peak, its kept steps included
    if (rank == 0 && !channel->taskEnd(task.task(), code, wallSeconds() - start, 10))
      spdlog::warn("session {}: the scheduler did not answer the end of task {}", target.sessionId, task.task());
  }
  MPI_Comm_free(&control);
  return rc;
}

}  // namespace worker
