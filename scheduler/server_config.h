// farm-scheduler's settings: command-line options, also from a TOML config
// file (--config; the keys are the long option names). docs/scheduler.md
// lists them with their defaults.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace scheduler {

struct ServerConfig {
  std::string listen = "tcp://127.0.0.1:5555";
  std::string workerListen;    // "" : the client host, a port kept in the queue's database
  std::string workerEndpoint;  // what workers connect to; "" : the bound worker address
  std::string endpointFile;    // write the bound client endpoint here (tests pick ports with '*')
  std::string db = "farm-queue.sqlite";
  std::string dataRoot = ".";
  std::string outputRoot = "farm-output";
  int ranks = 2;               // ranks in use at once, over all tasks (with --hosts and no --ranks: all its slots)
  bool ranksGiven = false;     // --ranks was given
  int ranksPerTask = 0;        // 0: min(ranks, 2)
  int threadsPerRank = 0;      // 0: cores / ranks
  std::string launcher = "local";
  std::string hosts;           // local launcher: nodes and slots, "node1:2,node2:2" ("": this machine)
  double nodeQuarantine = 600; // a lost node takes no task for this long
  std::string mpirun = "mpirun";
  std::string mpirunArgs = "--bind-to none";
  std::string srun = "srun --mpi=pmix";
  std::string sbatchArgs;
  std::string farmRender, farmAssemble;  // "": beside farm-scheduler, then in PATH
  std::string keys;            // folder with server.key / server.pub
  std::string clients;         // folder of allowed client keys ("": KEYS/clients)
  bool insecure = false;
  double heartbeatSeconds = 2;
  bool previews = true;        // --no-previews: farm-render sends no live previews
  double heartbeatTimeout = 30;
  double startTimeout = 120;   // launch to first word from farm-render (not counting Slurm's queue)
  int maxAttempts = 3;
  int chunkFrames = 0;         // 0: automatic (tasks of about taskSeconds)
  double taskSeconds = 60;
  double samplesPerSecond = 20e6;  // per rank, for the automatic chunk size
  std::string videoAssembly = "encode";
  // encode: segments are raw yuv420p while a job's frames take at most this
  // many bytes raw (and the disk has room), else lossless RGB H.264 (segment_form.h).
  std::string rawSegments = "2G";
  // encode: the assembly starts with the first segment and encodes each one as
  // it comes, beside the later chunks (holding no rank); false: after the last.
  // Default on: with raw segments it is one task's own encode, beside the
  // render as in one task (docs/scheduler.md, "Assembly").
  bool assemblyOverlap = true;
  bool assemblyOverlapGiven = false;
  int64_t maxMessageBytes = 16 << 20;
  int64_t maxPixels = 8192LL * 8192;
  int maxFrames = 100000;
  int64_t maxViews = 1000000;  // views x time steps of a samples job
  int maxQueuedPerClient = 100;
  int fetchChunkBytes = 1 << 20;
  bool keepTaskOutputs = false;
  double stopAfter = 0;        // > 0: stop by itself after this many seconds (tests, demos)
  std::string logLevel = "info";
  // Warm sessions (scheduler/sessions/): render tasks run in `farm-render --serve` sessions that keep their data.
  bool sessions = true;        // --no-sessions: every task its own launch
  double sessionIdle = 60;     // an idle session ends after this many seconds (under Slurm 30 unless given)
  bool sessionIdleGiven = false;
  int sessionMax = 0;          // sessions at once (0: no limit)
  double sessionMaxHold = 0;   // a session takes no task this long after its start (0: no limit)
  std::string sessionHold = "1G";  // volume bytes a session's rank keeps between tasks
  std::string sessionMemory;       // what the sessions on one node may use; "": 3/4 of this machine's; "0": no limit
};

void addServerOptions(CLI::App& app, ServerConfig& config);
// Fills the defaults that depend on others and checks the whole; throws
// std::invalid_argument with what to change.
void finishConfig(ServerConfig& config, const std::string& programPath);

}  // namespace scheduler
