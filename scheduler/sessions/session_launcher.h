// Warm sessions behind the Launcher interface: a render task is handed to a
// running `farm-render --serve` session that holds its dataset (same
// dataset, ranks and placement), or to a session started for it; the
// dispatcher follows it as any launch (poll, stop, kill), and the task
// reports on the worker endpoint as a cold launch does. So the dispatcher
// does not know sessions exist, and `--no-sessions` is this launcher left out.
//
// Sessions are launches of the inner launcher: mpirun here or on a host list,
// or one Slurm allocation each (`srun farm-render --serve`), which Slurm
// places; its nodes are learned from Slurm once it runs. One runs
// one task at a time, and holds the datasets of the tasks it ran (its ranks
// keep their loaded steps, up to --session-hold per rank). A session's shape
// is what a task must share with it: its ranks, their placement and threads.
// A task goes, in this order (the placement rule, docs/scheduler.md):
//   1. to an idle session of its shape that holds its dataset;
//   2. to a new session, when one fits beside the others without ending any
//      (the sessions' ranks within `maxRanks`, their memory within the budget);
//   3. to an idle session of its shape that holds other data: it loads the
//      task's dataset beside its own (no session is ended for it, no mpirun
//      started); under a memory budget, only where the node has room for it
//      holding up to --session-hold per rank;
//   4. to a new session after idle sessions are ended to make room, least
//      recently used first (the log names each).
// So a task never ends a session it could have run in, and a few datasets
// cycling through the slots cost no session start. An idle session ends after
// `idleSeconds`. A task whose
// session dies (a rank killed, MPI_Abort, the scheduler's Stop) ends with it:
// its poll says Exited with the session's code, the dispatcher retries it,
// and the retry starts a fresh session. Stop and kill end the whole session.
// With a memory budget per node (session_budget.h), a session starts only when
// the sessions on its nodes leave room for it: idle ones are evicted first,
// least recently used first, and the new one starts once they have ended; a
// task with no room even then runs as a launch of its own (the log says so).
//
// Every running session has a record (its launch id) in `stateDir`; a new
// launcher follows the recorded sessions it can reach again and kills the
// rest before anything runs, and kills too every launch the inner launcher
// knows under this launcher's session name that no record names (Slurm's
// jobs by name: a scheduler killed between sbatch and the record). So a
// restarted scheduler leaves none running unknown (the sessions also end
// themselves when the scheduler has not answered for `orphanSeconds`).
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <memory>
#include <string>
#include <vector>

#include "scheduler/launcher.h"

namespace scheduler {

struct SessionLauncherOptions {
  std::string listen = "tcp://127.0.0.1:*";  // the session endpoint
  std::string advertise;                     // what sessions dial ("": the bound address; a port "*": the bound port)
  std::string serverPublicKey, serverSecretKey;  // Z85 CURVE pair; empty: no CURVE
  std::string farmRender;                    // launches of this program are render tasks
  std::string stateDir;                      // session records and logs
  double idleSeconds = 60;
  double orphanSeconds = 30;
  double silentSeconds = 10;                 // an idle session that does not beat this long is killed
  int maxRanks = 0;                          // ranks all sessions hold at once (0: no limit)
  std::string holdPerRank = "1G";            // farm-render --hold-per-rank
  uint64_t memoryPerNode = 0;                // what all sessions on one node may use (0: no limit)
  // A site's limits on what sessions hold (docs/scheduler.md, "Warm sessions under Slurm"):
  int maxSessions = 0;           // sessions at once (0: no limit); beyond it idle ones are evicted, or the task runs cold
  double maxHoldSeconds = 0;     // a session takes no task this long after its start, and ends once idle (0: no limit)
  double allocationSeconds = 0;  // each session launch's time limit (Slurm's --time; 0: the launcher's default)
};

// What places a task (see the rule above): its dataset (farm/job/dataset_identity.h)
// and its shape (ranks, their placement, threads). Empty when the job cannot
// be read (the task then runs cold and says why itself; `why` gets the
// parser's message).
struct SessionKey {
  std::string dataset, shape;
};
SessionKey sessionKeyOf(const LaunchSpec& spec, std::string* why = nullptr);

class SessionLauncher : public Launcher {
 public:
  // `inner` starts the sessions and runs whatever is not a render task.
  SessionLauncher(Launcher& inner, SessionLauncherOptions options);
  ~SessionLauncher() override;  // ends every session
  const char* name() const override { return "sessions"; }
  std::string launch(const LaunchSpec& spec) override;
  std::map<std::string, LaunchPoll> poll(const std::vector<std::string>& ids) override;
  void stop(const std::string& id) override;
  void kill(const std::string& id) override;
  bool owns(const std::string& id) const override;
  double pollSeconds() const override;
  std::vector<LostNode> lostNodes(const std::string& id, const std::vector<std::string>& nodes,
                                  const std::string& log) override;
  std::vector<std::string> nodesOf(const std::string& id) override;
  bool choosesNodes() const override { return inner_.choosesNodes(); }
  int capacity(const std::vector<std::string>& excluded) override { return inner_.capacity(excluded); }

  // Ends idle sessions past their idle time, reaps ended ones. poll() calls it;
  // call it when nothing else polls.
  void housekeeping();
  std::string endpoint() const;
  // What every session's launch is named before its id (Slurm's job name):
  // "volfarm-session-HASH-", the hash of `stateDir`, so two schedulers that
  // share a cluster tell their sessions apart.
  std::string launchNamePrefix() const;
  // Readable when a task has ended in its session (its poll() changed): the
  // scheduler's loop polls it beside its sockets, so that a task's end
  // dispatches the next one at once. Drain it with drainWake().
  int wakeFd() const;
  void drainWake();

  struct SessionInfo {
    int64_t id = 0;
    std::string shape, launchId, state;  // starting, idle, busy, ending
    std::vector<std::string> datasets;   // it holds, by the rule above
    int ranks = 0, tasksDone = 0;
    uint64_t heldBytes = 0;
    uint64_t nodePeakBytes = 0;  // the most its ranks on one node used
  };
  std::vector<SessionInfo> sessions() const;
  int sessionsStarted() const;
  int sessionsEvicted() const;  // for the memory budget or for ranks
  int sessionsReused() const;   // times an idle session took a dataset it did not hold (rule 3)

 private:
  std::string sessionLaunchOf(const std::string& taskId) const;  // "" when the task ended
  // Makes room for a new session of `ranks` on `nodes` (the ranks it has on
  // each; under a launcher that places them, Slurm, the nodes it may land on,
  // each with the most ranks it may get there): locked; unlocks while evicted
  // sessions end. False when the budget has no room even without idle
  // sessions. Under Slurm `exclude` gets the nodes still without room: the
  // allocation must not use them, so the budget holds before it is asked for.
  // `job` names the task's job file in the log; `budgetKey` is the new
  // session's (State::budgetKeyOf).
  bool makeRoom(std::unique_lock<std::mutex>& lock, const std::string& budgetKey, const std::map<std::string, int>& nodes,
                int ranks, const std::string& job, std::vector<std::string>& exclude);
  struct State;
  Launcher& inner_;
  std::unique_ptr<State> state_;
};

}  // namespace scheduler
