#include "scheduler/server_config.h"

#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <thread>

#include "scheduler/host_pool.h"
#include "scheduler/process_session.h"
#include "scheduler/sessions/session_budget.h"

namespace scheduler {

namespace fs = std::filesystem;

void addServerOptions(CLI::App& app, ServerConfig& c) {
  // A later value wins (a script's defaults, then the caller's).
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.add_option("--listen", c.listen, "client endpoint (ZeroMQ ROUTER), e.g. tcp://127.0.0.1:5555 ('*' port: any)");
  app.add_option("--worker-listen", c.workerListen, "worker endpoint to bind (default: the client host, a kept port)");
  app.add_option("--worker-endpoint", c.workerEndpoint, "worker endpoint as farm-render must dial it (default: the bound one)");
  app.add_option("--endpoint-file", c.endpointFile, "write the bound client endpoint into this file");
  app.add_option("--db", c.db, "SQLite queue file (created if missing)");
  app.add_option("--data-root", c.dataRoot, "datasets are named relative to this folder, and only inside it");
  app.add_option("--output-root", c.outputRoot, "jobs' folders: task outputs, logs and results");
  app.add_option_function<int>(
      "--ranks", [&c](int r) { c.ranks = r, c.ranksGiven = true; },
      "MPI ranks in use at once over all tasks (default: all slots of --hosts, else 2)");
  app.add_option("--ranks-per-task", c.ranksPerTask, "ranks of one task (default min(ranks, 2)); a job may ask for fewer or more");
  app.add_option("--threads-per-rank", c.threadsPerRank, "render threads per rank (default cores / ranks)");
  app.add_option("--launcher", c.launcher, "local (mpirun here) or slurm (sbatch)")->check(CLI::IsMember({"local", "slurm"}));
  app.add_option("--hosts", c.hosts, "local launcher: the nodes mpirun may use and their slots, e.g. node1:2,node2:2 "
                 "(each task gets slots of its own; default: this machine)");
  app.add_option("--node-quarantine", c.nodeQuarantine, "seconds a lost node (crashed or cut off) takes no task");
  app.add_option("--mpirun", c.mpirun, "mpirun of the local launcher");
  app.add_option("--mpirun-args", c.mpirunArgs, "mpirun options before -np (default: --bind-to none)");
  app.add_option("--srun", c.srun, "how a Slurm batch job starts the ranks");
  app.add_option("--sbatch-args", c.sbatchArgs, "extra sbatch options, e.g. --partition=render");
  app.add_option("--farm-render", c.farmRender, "farm-render program (default: beside farm-scheduler, else PATH)");
  app.add_option("--farm-assemble", c.farmAssemble, "farm-assemble program (default: beside farm-scheduler, else PATH)");
  app.add_option("--keys", c.keys, "folder with server.key and server.pub (farm-scheduler keygen DIR)");
  app.add_option("--clients", c.clients, "folder of allowed client public keys NAME.pub (default KEYS/clients)");
  app.add_flag("--insecure", c.insecure, "no CURVE: plain text, any client (a loopback demo only)");
  app.add_option("--heartbeat", c.heartbeatSeconds, "seconds between farm-render's heartbeats");
  app.add_flag("!--no-previews", c.previews,
               "farm-render sends no live previews (small PNGs of the latest finished frame, at most one a second)");
  app.add_option("--heartbeat-timeout", c.heartbeatTimeout, "a task silent this long is killed and retried");
  app.add_option("--start-timeout", c.startTimeout, "seconds from launch to farm-render's first word");
  app.add_option("--max-attempts", c.maxAttempts, "attempts per task before its job fails");
  app.add_option("--chunk-frames", c.chunkFrames, "frames (time steps) per task; 0: tasks of about --task-seconds");
  app.add_option("--task-seconds", c.taskSeconds, "the length the automatic chunk size aims at");
  app.add_option("--samples-per-second", c.samplesPerSecond, "ray samples per second per rank, for the chunk size");
  app.add_option("--video-assembly", c.videoAssembly, "encode (raw or lossless segments, one final encode) or concat")
      ->check(CLI::IsMember({"encode", "concat"}));
  app.add_flag_function(
         "--assembly-overlap,!--no-assembly-overlap",
         [&c](int64_t n) { c.assemblyOverlap = n > 0, c.assemblyOverlapGiven = true; },
         "encode: the final encode starts with a video's first segment and takes each one as it is done, while the "
         "later chunks render (the default), or it starts after the last");
  app.add_option("--max-message-bytes", c.maxMessageBytes, "largest request accepted");
  app.add_option("--max-pixels", c.maxPixels, "largest image or frame (width x height)");
  app.add_option("--max-frames", c.maxFrames, "most frames of a video job");
  app.add_option("--max-views", c.maxViews, "most views x time steps of a samples job");
  app.add_option("--max-queued-per-client", c.maxQueuedPerClient, "most queued or running jobs of one client");
  app.add_option("--fetch-chunk-bytes", c.fetchChunkBytes, "bytes per fetch reply");
  app.add_flag("--keep-task-outputs", c.keepTaskOutputs, "keep segments and partial sample sets after assembly");
  app.add_option("--stop-after", c.stopAfter, "stop by itself after this many seconds (tests, demos)");
  app.add_option("--log-level", c.logLevel, "trace|debug|info|warn|error|off");
  app.add_flag("--sessions,!--no-sessions", c.sessions,
               "run render tasks in warm farm-render --serve sessions (the default), or each as its own launch");
  app.add_option_function<double>(
      "--session-idle", [&c](double s) { c.sessionIdle = s, c.sessionIdleGiven = true; },
      "seconds an idle warm session keeps its ranks and data (default 60, under --launcher slurm 30)");
  app.add_option("--session-max", c.sessionMax,
                 "most sessions at once (0: no limit); beyond it idle ones are evicted, or the task runs as a launch "
                 "of its own");
  app.add_option("--session-max-hold", c.sessionMaxHold,
                 "seconds after its start a session takes no more tasks and ends once idle (0: no limit); under "
                 "Slurm also its allocation's --time, with room for its last task");
  const auto isSize = [](const std::string& s) {
    try {
      (void)sizeBytes(s);
      return std::string();
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
  };
  app.add_option("--session-hold", c.sessionHold, "volume bytes a session's rank keeps between tasks, e.g. 1G")
      ->check(isSize);
  app.add_option("--raw-segments", c.rawSegments,
                 "encode: a video's segments are raw yuv420p frames (nothing to decode or convert in the final encode) "
                 "while all its frames take at most this many bytes raw and the disk has room for them, e.g. 2G; "
                 "above it, or 0, lossless RGB H.264")
      ->check(isSize);
  app.add_option("--session-memory", c.sessionMemory,
                 "memory all sessions on one node may use, e.g. 16G (default: 3/4 of this machine's; 0: no limit); "
                 "idle sessions are evicted to make room")
      ->check(isSize);
  app.set_config("--config", "", "TOML file of these options (key = value, long names)");
}

namespace {

// A sibling program of farm-scheduler (installed side by side, or the build tree).
std::string companion(const std::string& given, const std::string& name, const std::string& programPath,
                      const char* buildFolder) {
  if (!given.empty()) {
    const std::string found = findProgram(given);
    if (found.empty()) throw std::invalid_argument("cannot find " + given);
    return found;
  }
  const fs::path here = fs::path(programPath).parent_path();
  for (const fs::path& p : {here / name, here.parent_path() / buildFolder / name})
    if (access(p.c_str(), X_OK) == 0) return fs::absolute(p).string();
  const std::string found = findProgram(name);
  if (found.empty()) throw std::invalid_argument("cannot find " + name + ": give --" + name);
  return found;
}

}  // namespace

void finishConfig(ServerConfig& c, const std::string& programPath) {
  if (!c.hosts.empty()) {
    if (c.launcher != "local") throw std::invalid_argument("--hosts is for the local launcher (Slurm places the ranks itself)");
    int slots = 0;
    for (const auto& [host, n] : parseHosts(c.hosts)) slots += n;  // throws on a bad list
    if (!c.ranksGiven) c.ranks = slots;
    if (c.ranks > slots)
      throw std::invalid_argument("--ranks " + std::to_string(c.ranks) + " is more than the " + std::to_string(slots) +
                                  " slots of --hosts");
  }
  if (c.ranks < 1) throw std::invalid_argument("--ranks must be at least 1");
  if (!(c.nodeQuarantine >= 0)) throw std::invalid_argument("--node-quarantine must be at least 0");
  if (c.ranksPerTask <= 0) c.ranksPerTask = std::min(c.ranks, 2);
  if (c.ranksPerTask > c.ranks) throw std::invalid_argument("--ranks-per-task is more than --ranks");
  if (c.threadsPerRank <= 0) c.threadsPerRank = std::max(1, int(std::thread::hardware_concurrency()) / c.ranks);
  if (c.maxAttempts < 1) throw std::invalid_argument("--max-attempts must be at least 1");
  if (!c.sessionIdleGiven && c.launcher == "slurm") c.sessionIdle = 30;
  // The final encode beside the chunks: with raw segments it costs what one
  // task's own encode costs, beside its render (docs/scheduler.md, "Assembly").
  if (!c.assemblyOverlapGiven) c.assemblyOverlap = true;
  if (!(c.sessionIdle >= 0)) throw std::invalid_argument("--session-idle must be 0 or more seconds");
  if (c.sessionMax < 0) throw std::invalid_argument("--session-max must be 0 (no limit) or more");
  if (!(c.sessionMaxHold >= 0)) throw std::invalid_argument("--session-max-hold must be 0 (no limit) or more seconds");
  if (!(c.heartbeatSeconds > 0) || !(c.heartbeatTimeout > c.heartbeatSeconds))
    throw std::invalid_argument("--heartbeat-timeout must be longer than --heartbeat");
  if (c.maxMessageBytes < 1024) throw std::invalid_argument("--max-message-bytes must be at least 1024");
  if (c.fetchChunkBytes < 1024 || c.fetchChunkBytes > (64 << 20))
    throw std::invalid_argument("--fetch-chunk-bytes must be from 1 KiB to 64 MiB");
  std::error_code ec;
  if (!fs::is_directory(c.dataRoot, ec)) throw std::invalid_argument("--data-root " + c.dataRoot + " is not a folder");
  c.dataRoot = fs::canonical(c.dataRoot).string();
  fs::create_directories(c.outputRoot, ec);
  if (ec) throw std::invalid_argument("cannot create --output-root " + c.outputRoot + ": " + ec.message());
  c.outputRoot = fs::canonical(c.outputRoot).string();
  if (!c.insecure) {
    if (c.keys.empty()) throw std::invalid_argument("give --keys DIR (farm-scheduler keygen DIR), or --insecure for a loopback demo");
    if (c.clients.empty()) c.clients = (fs::path(c.keys) / "clients").string();
  }
  c.farmRender = companion(c.farmRender, "farm-render", programPath, "worker");
  c.farmAssemble = companion(c.farmAssemble, "farm-assemble", programPath, "tools");
}

}  // namespace scheduler
