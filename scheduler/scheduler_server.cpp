#include "scheduler/scheduler_server.h"

#include <unistd.h>

#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <zmq.hpp>

#include "farm/core/atomic_file.h"
#include "proto/curve_keys.h"
#include "scheduler/client_service.h"
#include "scheduler/dispatcher.h"
#include "scheduler/host_pool.h"
#include "scheduler/job_store.h"
#include "scheduler/local_launcher.h"
#include "scheduler/slurm_launcher.h"
#include "scheduler/zap_authenticator.h"

namespace scheduler {

namespace {

constexpr double kTickSeconds = 0.2;
constexpr double kWatchKeepAlive = 2;    // a watcher hears at least this often
constexpr double kWatchMinGap = 0.2;     // and at most this often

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

std::string hostOf(const std::string& endpoint) {
  const size_t a = endpoint.find("://"), b = endpoint.rfind(':');
  return a == std::string::npos || b == std::string::npos || b < a + 3 ? "127.0.0.1" : endpoint.substr(a + 3, b - a - 3);
}

// Binds the worker socket: the configured endpoint, else the one of the
// last run (so surviving tasks find us again), else a new port on the
// client host.
std::string bindWorkerSocket(zmq::socket_t& socket, const ServerConfig& config, JobStore& store,
                             const std::string& clientEndpoint) {
  if (!config.workerListen.empty()) {
    socket.bind(config.workerListen);
  } else {
    const std::string kept = store.setting("worker_endpoint");
    bool bound = false;
    if (!kept.empty()) {
      try {
        socket.bind(kept);
        bound = true;
      } catch (const zmq::error_t& e) {
        spdlog::warn("cannot bind the worker endpoint {} of the last run ({}): tasks still running from then "
                     "cannot report again", kept, e.what());
      }
    }
    if (!bound) socket.bind("tcp://" + hostOf(clientEndpoint) + ":*");
  }
  const std::string endpoint = socket.get(zmq::sockopt::last_endpoint);
  store.setSetting("worker_endpoint", endpoint);
  return endpoint;
}

// Tasks on other nodes (Slurm's, or --hosts) dial the worker endpoint from
// there: a loopback address is this machine's alone.
void warnIfWorkersCannotReach(const std::string& endpoint, const ServerConfig& config) {
  const std::string host = hostOf(endpoint);
  const bool loopback = host.rfind("127.", 0) == 0 || host == "localhost" || host == "[::1]" || host == "::1";
  bool remote = config.launcher == "slurm";
  char self[256] = {};
  ::gethostname(self, sizeof self - 1);
  for (const auto& [node, slots] : parseHosts(config.hosts))
    remote = remote || (node != "localhost" && node != self && node.rfind("127.", 0) != 0);
  if (loopback && remote)
    spdlog::warn("the worker endpoint {} is loopback, but tasks run on other nodes ({}): farm-render there cannot "
                 "reach it and its tasks will time out; give --worker-listen tcp://ADDRESS:PORT (or --listen) with an "
                 "address the nodes reach (on the simulated cluster: deploy/slurm/local-cluster.sh head-address)",
                 endpoint, config.launcher == "slurm" ? "the Slurm launcher" : "--hosts " + config.hosts);
}

struct Watch {
  int64_t job = 0;
  double lastSent = 0;
  bool due = false;
};

}  // namespace

std::atomic<bool>& stopRequested() {
  static std::atomic<bool> flag{false};
  return flag;
}

int runScheduler(const ServerConfig& config) {
  const double started = wallNow();
  zmq::context_t context(1);
  std::unique_ptr<ZapAuthenticator> zap;
  wire::CurveKeyPair keys;
  if (!config.insecure) {
    keys = wire::readKeyPair(config.keys, "server");
    wire::readAllowedKeys(config.clients);  // refuse to start without the folder
    zap = std::make_unique<ZapAuthenticator>(context, config.clients);
  } else {
    spdlog::warn("--insecure: no encryption and no client authentication; use it for a loopback demo only");
  }

  JobStore store(config.db);
  zmq::socket_t clients(context, zmq::socket_type::router), workers(context, zmq::socket_type::router);
  // A reply to a client that has gone fails (and ends its watches) instead
  // of vanishing.
  clients.set(zmq::sockopt::router_mandatory, true);
  for (zmq::socket_t* s : {&clients, &workers}) {
    s->set(zmq::sockopt::linger, 0);
    // Over this, ZeroMQ drops the connection; up to it we answer with an error.
    s->set(zmq::sockopt::maxmsgsize, int64_t(4) * config.maxMessageBytes);
  }
  if (!config.insecure) {
    wire::makeCurveServer(clients, keys, kClientDomain);
    wire::makeCurveServer(workers, keys, kWorkerDomain);
  }
  clients.bind(config.listen);
  const std::string clientEndpoint = clients.get(zmq::sockopt::last_endpoint);
  const std::string workerBound = bindWorkerSocket(workers, config, store, clientEndpoint);
  const std::string workerEndpoint = config.workerEndpoint.empty() ? workerBound : config.workerEndpoint;

  LocalLauncherOptions localOptions;
  localOptions.mpirun = config.mpirun;
  localOptions.mpirunArgs = words(config.mpirunArgs);
  LocalLauncher local(localOptions);
  std::unique_ptr<SlurmLauncher> slurm;
  if (config.launcher == "slurm") {
    SlurmLauncherOptions o;
    o.srun = words(config.srun);
    o.sbatchArgs = words(config.sbatchArgs);
    slurm = std::make_unique<SlurmLauncher>(o);
  }
  Launcher& render = slurm ? static_cast<Launcher&>(*slurm) : local;
  Dispatcher dispatcher(config, store, render, local);
  dispatcher.setWorkerEndpoint(workerEndpoint, config.insecure ? "" : keys.publicKey);
  ClientService service(config, store, dispatcher);
  dispatcher.recover(wallNow());

  if (!config.endpointFile.empty()) writeFileAtomically(config.endpointFile, clientEndpoint);
  spdlog::info("farm-scheduler {} listening on {} (clients{}), {} (workers); {} ranks, {} launcher{}; queue {}",
               ::getpid(), clientEndpoint, config.insecure ? ", insecure" : ", CURVE", workerEndpoint, config.ranks,
               render.name(), config.hosts.empty() ? "" : " on " + config.hosts, config.db);
  warnIfWorkersCannotReach(workerEndpoint, config);

  std::map<std::pair<std::string, uint64_t>, Watch> watches;  // (client routing id, request id)
  double nextTick = 0;
  // False when the client is gone (its watches end with it).
  auto sendTo = [&](const std::string& routing, const std::string& body) {
    try {
      if (!clients.send(zmq::buffer(routing), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) return true;
      (void)clients.send(zmq::buffer(body), zmq::send_flags::dontwait);  // full: this one is dropped
      return true;
    } catch (const zmq::error_t& e) {
      if (e.num() == EHOSTUNREACH) return false;
      throw;
    }
  };
  while (!stopRequested()) {
    if (config.stopAfter > 0 && wallNow() - started > config.stopAfter) {
      spdlog::info("stopping after {} s (--stop-after)", config.stopAfter);
      break;
    }
    zmq::pollitem_t items[] = {{clients.handle(), 0, ZMQ_POLLIN, 0}, {workers.handle(), 0, ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, 2, std::chrono::milliseconds(50));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;  // a signal: the loop looks at the stop flag
      throw;
    }
    const double now = wallNow();
    // Clients: [routing id][one body frame].
    for (int n = 0; n < 100 && (items[0].revents & ZMQ_POLLIN); ++n) {
      zmq::message_t routing;
      if (!clients.recv(routing, zmq::recv_flags::dontwait)) break;
      std::vector<zmq::message_t> body;
      while (clients.get(zmq::sockopt::rcvmore)) {
        zmq::message_t m;
        (void)clients.recv(m);
        body.push_back(std::move(m));
      }
      std::string owner = "insecure";
      if (!config.insecure && !body.empty()) {
        try {
          owner = body.front().gets("User-Id");
        } catch (const zmq::error_t&) {
          owner = "";
        }
      }
      ClientReplies out;
      if (body.size() != 1)
        out = service.handle(owner, "\x01", 1, now);  // malformed on purpose: a clear error for a multipart message
      else
        out = service.handle(owner, body.front().data(), body.front().size(), now);
      const std::string id = routing.to_string();
      for (const std::string& r : out.replies) sendTo(id, r);
      if (out.watch) watches[{id, out.watch->requestId}] = {out.watch->job, now, false};
    }
    // Workers: [routing id][one body frame]; every message is answered.
    for (int n = 0; n < 100 && (items[1].revents & ZMQ_POLLIN); ++n) {
      zmq::message_t routing, body;
      if (!workers.recv(routing, zmq::recv_flags::dontwait)) break;
      if (workers.get(zmq::sockopt::rcvmore)) (void)workers.recv(body);
      while (workers.get(zmq::sockopt::rcvmore)) {
        zmq::message_t extra;
        (void)workers.recv(extra);
      }
      std::string answer;
      try {
        answer = dispatcher.handleWorker(body.data(), body.size(), now);
      } catch (const std::exception& e) {  // e.g. the queue could not be written: keep serving
        spdlog::error("worker message: {}", e.what());
        continue;
      }
      workers.send(routing, zmq::send_flags::sndmore);
      workers.send(zmq::buffer(answer), zmq::send_flags::dontwait);
    }
    if (now >= nextTick) {
      try {
        dispatcher.tick(now);
      } catch (const std::exception& e) {
        spdlog::error("dispatcher: {}", e.what());
      }
      nextTick = now + kTickSeconds;
    }
    // Watchers.
    const std::set<int64_t> changed = dispatcher.takeChangedJobs();
    for (auto it = watches.begin(); it != watches.end();) {
      Watch& w = it->second;
      w.due = w.due || changed.count(w.job) > 0;
      if ((w.due && now - w.lastSent >= kWatchMinGap) || now - w.lastSent >= kWatchKeepAlive) {
        bool final = false, delivered = true;
        try {
          delivered = sendTo(it->first.first, service.progressEvent(w.job, it->first.second, now, final));
        } catch (const std::exception& e) {
          spdlog::error("watch of job {}: {}", w.job, e.what());
        }
        w.lastSent = now;
        w.due = false;
        if (final || !delivered) {
          it = watches.erase(it);
          continue;
        }
      }
      ++it;
    }
  }
  if (dispatcher.liveTasks() > 0)
    spdlog::info("leaving {} running task(s) running: a farm-scheduler started on {} follows them again",
                 dispatcher.liveTasks(), config.db);
  return 0;
}

}  // namespace scheduler
