// Runs the queue: launches queued tasks on the free ranks, follows them
// (launcher polls, farm-render's heartbeats and progress on the worker
// socket), retries a failed task alone, fails the job after --max-attempts,
// assembles and publishes results, and stops what a cancel stops.
//
// A task attempt is judged when its processes are gone: it succeeded when it
// exited 0 (or, when its exit code is unknown after a restart, when it sent
// its result) and its output exists; outputs are written atomically, so an
// output under its name is complete. A task that sends nothing for
// --heartbeat-timeout is killed (all processes of its session) and retried.
//
// After a restart (recover()), a running task whose processes still live is
// re-attached: its heartbeats reach the same worker endpoint again. One whose
// processes are gone is judged as above; so no task runs twice at a time, and
// none is lost.
//
// Nodes: a failed attempt whose launcher says it lost a node (a crash or a
// partition: mpirun lost its daemon there, Slurm set it down) is retried
// without counting against --max-attempts, on the nodes left, with fewer
// ranks where they hold fewer; the lost node takes no task until its
// quarantine (--node-quarantine) ends.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>

#include "scheduler/job_previews.h"
#include "scheduler/host_pool.h"
#include "scheduler/job_store.h"
#include "scheduler/launcher.h"
#include "scheduler/server_config.h"

namespace scheduler {

class Dispatcher {
 public:
  // `render` runs render tasks (local or Slurm); `local` runs assembly here.
  Dispatcher(const ServerConfig& config, JobStore& store, Launcher& render, Launcher& local);

  // What farm-render is told to dial, and the key it must expect ("": no CURVE).
  void setWorkerEndpoint(const std::string& endpoint, const std::string& serverPublicKey);

  void recover(double now);
  void tick(double now);
  // One worker message in, the answer out (never throws on bad input).
  std::string handleWorker(const void* data, size_t size, double now);
  // The job is cancelled in the queue; its running tasks are stopped, its
  // folder removed when they are gone. False when it was already finished.
  bool cancelJob(int64_t job, double now);

  int liveDone(const TaskRow& task) const;  // -1: no live progress
  // Where the running attempt of a task runs ("node1:2,node2:2", or its nodes), "" when unknown.
  std::string liveNodes(const TaskRow& task) const;
  std::vector<std::string> lostNodes(double now) const { return hosts_.lostNodes(now); }
  std::set<int64_t> takeChangedJobs();
  // Jobs that ended (done, failed, cancelled) since the last call: their
  // watchers hear it at once.
  std::set<int64_t> takeEndedJobs();
  // A task has sent its result or failure and its processes are about to
  // end: the loop ticks soon to judge it (a cold launch's exit wakes nothing).
  bool awaitsExit() const;
  int freeRanks() const;
  size_t liveTasks() const { return live_.size(); }
  std::string jobFolder(int64_t job) const;
  const JobPreviews& previews() const { return previews_; }

 private:
  struct Live {
    TaskRow task;
    int attempt = 0;
    std::string launchId;
    double deadline = 0;       // heartbeat (or start) deadline, wall seconds
    bool reports = true;       // farm-render reports; farm-assemble does not
    bool attached = false;     // heard from it
    int done = -1;
    double lastProgressWrite = 0;
    bool resultReceived = false;
    std::string failure;       // what farm-render said
    std::string stopReason;    // "" until stopped: "cancelled", or why it was killed
    double killAt = 0;         // when stop turns into kill
    int ranks = 0;             // ranks it runs on (fewer than the task's after a node was lost)
    std::string slots;         // --hosts slots it holds ("node1:2,node2:2"), "" otherwise
    std::vector<std::string> nodes;  // nodes it runs on, where known (slots, farm-render's hello, Slurm)
  };

  void launchNext(double now);
  // Its assembly follows the segments as they come (farm-assemble --follow).
  bool assemblyFollows(const JobRow& job) const;
  // Ranks the farm can run at once now: --ranks, less what lost nodes held.
  int capacity(double now);
  // The nodes a failed attempt lost, marked lost; "" when it lost none.
  std::string noteLostNodes(Live& live, double now);
  void launch(const TaskRow& task, double now);
  void judge(Live& live, int exitCode, bool exitKnown, double now);
  void judgeInTransaction(Live& live, int exitCode, bool exitKnown, double now);
  void taskFailed(Live& live, const std::string& error, bool counts, double now);
  void finalizeJob(int64_t job, double now);
  void stopLive(Live& live, const std::string& reason, double now);
  void removeCancelledFolders();
  Launcher& launcherOf(const std::string& launchId);
  std::string outputPath(const TaskRow& task) const;
  std::string logPath(const TaskRow& task) const;
  bool outputExists(const TaskRow& task) const;
  void writeJobFile(int64_t job);

  const ServerConfig& config_;
  JobStore& store_;
  Launcher& render_;
  Launcher& local_;
  std::string workerEndpoint_, serverPublicKey_;
  std::map<std::string, Live> live_;  // by task id "JOB/INDEX"
  std::set<int64_t> changed_, ended_;
  JobPreviews previews_;              // the latest live preview of each job
  std::set<int64_t> cancelledJobs_;   // folders to remove once their tasks are gone
  std::map<const Launcher*, double> lastPoll_;
  HostPool hosts_;                    // --hosts slots, and lost nodes in quarantine
  int capacity_ = 0;                  // what the nodes left take, asked at capacityAskedAt_
  double capacityAskedAt_ = -1e9;
  std::vector<std::string> capacityLost_;
  double now_ = 0;                    // of the last tick
  double lastAliveTouch_ = -1e9;      // following assemblies' alive files
};

}  // namespace scheduler
