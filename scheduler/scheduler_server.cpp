#include "scheduler/scheduler_server.h"

#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <memory>
#include <sstream>
#include <zmq.hpp>

#include "farm/core/atomic_file.h"
#include "scheduler/client_service.h"
#include "scheduler/dispatcher.h"
#include "scheduler/host_pool.h"
#include "scheduler/job_store.h"
#include "scheduler/job_watches.h"
#include "scheduler/local_launcher.h"
#include "scheduler/server_sockets.h"
#include "scheduler/sessions/session_budget.h"
#include "scheduler/sessions/session_launcher.h"
#include "scheduler/slurm_launcher.h"

namespace scheduler {

namespace {

// Dispatch is driven by events: a client's request (a submit, a cancel), a
// worker's message (a result) and a session's report of a task's end run the
// dispatcher at once. The tick is for what no event tells: timeouts, and the
// exit of a cold launch's processes (looked for every kExitTickSeconds once
// it has sent its result).
constexpr double kTickSeconds = 0.2;
constexpr double kExitTickSeconds = 0.02;
constexpr int kMessagesPerTurn = 100;  // per socket, so that neither starves the other

double wallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  std::string x;
  while (in >> x) w.push_back(x);
  return w;
}

void writeFileAtomically(const std::string& path, const std::string& text) {
  farm::AtomicFile out(path);
  {
    std::ofstream f(out.tempPath());
    f << text << "\n";
  }
  out.commit();
}

LocalLauncherOptions localOptions(const ServerConfig& config) {
  LocalLauncherOptions o;
  o.mpirun = config.mpirun;
  o.mpirunArgs = words(config.mpirunArgs);
  return o;
}

// Renders go to warm sessions where they are on (under Slurm or mpirun),
// else to Slurm where it is configured, else to mpirun here; the local
// launcher also runs what stays on this machine (assembly).
struct Launchers {
  Launchers(const ServerConfig& config, const ServerSockets& sockets)
      : local(localOptions(config)), sessionMpirun(localOptions(config)) {
    if (config.launcher == "slurm") {
      SlurmLauncherOptions o;
      o.srun = words(config.srun);
      o.sbatchArgs = words(config.sbatchArgs);
      slurm = std::make_unique<SlurmLauncher>(o);
    }
    // Warm sessions: render tasks go to farm-render --serve sessions, each its
    // own launch of the local launcher (mpirun) or of Slurm (one allocation).
    if (config.sessions) {
      SessionLauncherOptions o;
      o.listen = "tcp://" + hostOf(sockets.workerBound) + ":*";  // beside the worker endpoint, which the nodes reach
      // Dialled where the nodes dial the worker endpoint (--worker-endpoint: bound on 0.0.0.0, say, and named by a host).
      if (sockets.workerEndpoint != sockets.workerBound) o.advertise = "tcp://" + hostOf(sockets.workerEndpoint) + ":*";
      if (!config.insecure) o.serverPublicKey = sockets.keys.publicKey, o.serverSecretKey = sockets.keys.secretKey;
      o.farmRender = config.farmRender;
      o.stateDir = config.outputRoot + "/sessions";
      o.idleSeconds = config.sessionIdle;
      o.orphanSeconds = std::max(10.0, 3 * config.heartbeatSeconds);
      o.silentSeconds = config.heartbeatTimeout;  // an idle session is judged as a task is
      o.maxRanks = config.ranks;
      o.holdPerRank = config.sessionHold;
      o.memoryPerNode = config.sessionMemory.empty() ? machineMemoryBytes() / 4 * 3 : sizeBytes(config.sessionMemory);
      o.maxSessions = config.sessionMax;
      o.maxHoldSeconds = config.sessionMaxHold;
      // Room for the task a session runs when its hold ends: tasks are cut to about --task-seconds.
      if (config.sessionMaxHold > 0) o.allocationSeconds = config.sessionMaxHold + std::max(300.0, 4 * config.taskSeconds);
      if (o.memoryPerNode) spdlog::info("warm sessions: {} MiB of memory per node", o.memoryPerNode >> 20);
      Launcher& inner = slurm ? static_cast<Launcher&>(*slurm) : sessionMpirun;
      sessions = std::make_unique<SessionLauncher>(inner, o);
      if (slurm)
        spdlog::info("warm sessions under Slurm: one allocation each ({}...), held while idle for {:.0f} s{}{}",
                     sessions->launchNamePrefix(), config.sessionIdle,
                     config.sessionMaxHold > 0 ? ", for at most " + std::to_string(int(config.sessionMaxHold)) + " s" : "",
                     config.sessionMax > 0 ? ", at most " + std::to_string(config.sessionMax) + " at once" : "");
    }
  }
  Launcher& render() {
    return sessions ? static_cast<Launcher&>(*sessions) : slurm ? static_cast<Launcher&>(*slurm) : local;
  }

  LocalLauncher local;
  LocalLauncher sessionMpirun;  // the sessions' own launches
  std::unique_ptr<SlurmLauncher> slurm;
  std::unique_ptr<SessionLauncher> sessions;
};

// What one turn of the event loop does with each socket, the dispatcher's
// tick and the watches.
class ServerLoop {
 public:
  ServerLoop(const ServerConfig& config, ServerSockets& sockets, Dispatcher& dispatcher, ClientService& service,
             SessionLauncher* sessions)
      : config_(config), sockets_(sockets), dispatcher_(dispatcher), service_(service), sessions_(sessions) {}

  // Clients: [routing id][one body frame].
  void serveClients(double now) {
    zmq::socket_t& clients = sockets_.clients;
    for (int n = 0; n < kMessagesPerTurn; ++n) {
      zmq::message_t routing;
      if (!clients.recv(routing, zmq::recv_flags::dontwait)) break;
      std::vector<zmq::message_t> body;
      while (clients.get(zmq::sockopt::rcvmore)) {
        zmq::message_t m;
        (void)clients.recv(m);
        body.push_back(std::move(m));
      }
      ClientReplies out;
      if (body.size() != 1)
        out = service_.handle(ownerOf(body), "\x01", 1, now);  // malformed on purpose: a clear error for a multipart message
      else
        out = service_.handle(ownerOf(body), body.front().data(), body.front().size(), now);
      const std::string id = routing.to_string();
      for (const std::string& r : out.replies) sendToClient(id, r);
      if (out.watch) watches_.add(id, *out.watch, now);
      wake_ = true;  // a submit or cancel may free or fill ranks
    }
  }

  // Workers: [routing id][one body frame]; every message is answered.
  void serveWorkers(double now) {
    zmq::socket_t& workers = sockets_.workers;
    for (int n = 0; n < kMessagesPerTurn; ++n) {
      zmq::message_t routing, body;
      if (!workers.recv(routing, zmq::recv_flags::dontwait)) break;
      if (workers.get(zmq::sockopt::rcvmore)) (void)workers.recv(body);
      while (workers.get(zmq::sockopt::rcvmore)) {
        zmq::message_t extra;
        (void)workers.recv(extra);
      }
      std::string answer;
      try {
        answer = dispatcher_.handleWorker(body.data(), body.size(), now);
      } catch (const std::exception& e) {  // e.g. the queue could not be written: keep serving
        spdlog::error("worker message: {}", e.what());
        continue;
      }
      workers.send(routing, zmq::send_flags::sndmore);
      workers.send(zmq::buffer(answer), zmq::send_flags::dontwait);
      wake_ = true;  // a result: its task is about to end
    }
  }

  // A session said a task ended.
  void sessionWoke() {
    if (sessions_) sessions_->drainWake();
    wake_ = true;
  }

  // The dispatcher when an event woke the loop, else every kTickSeconds
  // (kExitTickSeconds while a task's exit is awaited); then the watchers of
  // jobs that changed.
  void tick(double now) {
    if (wake_ || now >= nextTick_) {
      wake_ = false;
      try {
        dispatcher_.tick(now);
        if (sessions_) sessions_->housekeeping();  // idle ones end even when no task polls
      } catch (const std::exception& e) {
        spdlog::error("dispatcher: {}", e.what());
      }
      nextTick_ = now + (dispatcher_.awaitsExit() ? kExitTickSeconds : kTickSeconds);
    }
    watches_.sendDue(dispatcher_.takeChangedJobs(), dispatcher_.takeEndedJobs(), now, service_,
                     [this](const std::string& routing, const std::string& body) { return sendToClient(routing, body); });
  }

 private:
  // The client's key name (ZAP's User-Id), "insecure" without CURVE.
  std::string ownerOf(std::vector<zmq::message_t>& body) const {
    if (config_.insecure || body.empty()) return "insecure";
    try {
      return body.front().gets("User-Id");
    } catch (const zmq::error_t&) {
      return "";
    }
  }

  // False when the client is gone (its watches end with it).
  bool sendToClient(const std::string& routing, const std::string& body) {
    zmq::socket_t& clients = sockets_.clients;
    try {
      if (!clients.send(zmq::buffer(routing), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) return true;
      (void)clients.send(zmq::buffer(body), zmq::send_flags::dontwait);  // full: this one is dropped
      return true;
    } catch (const zmq::error_t& e) {
      if (e.num() == EHOSTUNREACH) return false;
      throw;
    }
  }

  const ServerConfig& config_;
  ServerSockets& sockets_;
  Dispatcher& dispatcher_;
  ClientService& service_;
  SessionLauncher* sessions_;  // null without warm sessions
  JobWatches watches_;
  double nextTick_ = 0;
  bool wake_ = false;  // an event since the last dispatch
};

}  // namespace

std::atomic<bool>& stopRequested() {
  static std::atomic<bool> flag{false};
  return flag;
}

int runScheduler(const ServerConfig& config) {
  const double started = wallNow();
  zmq::context_t context(1);
  ServerSockets sockets(context, config);
  JobStore store(config.db);
  sockets.bind(config, store);

  Launchers launchers(config, sockets);
  Dispatcher dispatcher(config, store, launchers.render(), launchers.local);
  dispatcher.setWorkerEndpoint(sockets.workerEndpoint, config.insecure ? "" : sockets.keys.publicKey);
  ClientService service(config, store, dispatcher);
  dispatcher.recover(wallNow());

  if (!config.endpointFile.empty()) writeFileAtomically(config.endpointFile, sockets.clientEndpoint);
  spdlog::info("farm-scheduler {} listening on {} (clients{}), {} (workers); {} ranks, {} launcher{}; queue {}",
               ::getpid(), sockets.clientEndpoint, config.insecure ? ", insecure" : ", CURVE", sockets.workerEndpoint,
               config.ranks, launchers.render().name(), config.hosts.empty() ? "" : " on " + config.hosts, config.db);
  warnIfWorkersCannotReach(sockets.workerEndpoint, config);

  ServerLoop loop(config, sockets, dispatcher, service, launchers.sessions.get());
  while (!stopRequested()) {
    if (config.stopAfter > 0 && wallNow() - started > config.stopAfter) {
      spdlog::info("stopping after {} s (--stop-after)", config.stopAfter);
      break;
    }
    const int sessionWake = launchers.sessions ? launchers.sessions->wakeFd() : -1;
    zmq::pollitem_t items[] = {{sockets.clients.handle(), 0, ZMQ_POLLIN, 0},
                               {sockets.workers.handle(), 0, ZMQ_POLLIN, 0},
                               {nullptr, sessionWake, ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, sessionWake >= 0 ? 3 : 2, std::chrono::milliseconds(50));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;  // a signal: the loop looks at the stop flag
      throw;
    }
    const double now = wallNow();
    if (items[0].revents & ZMQ_POLLIN) loop.serveClients(now);
    if (items[1].revents & ZMQ_POLLIN) loop.serveWorkers(now);
    if (items[2].revents & ZMQ_POLLIN) loop.sessionWoke();
    loop.tick(now);
  }
  if (dispatcher.liveTasks() > 0)
    spdlog::info("leaving {} running task(s) running: a farm-scheduler started on {} follows them again",
                 dispatcher.liveTasks(), config.db);
  return 0;
}

}  // namespace scheduler
