#include "scheduler/server_sockets.h"

#include <unistd.h>

#include <spdlog/spdlog.h>

#include "scheduler/host_pool.h"

namespace scheduler {

std::string hostOf(const std::string& endpoint) {
  const size_t a = endpoint.find("://"), b = endpoint.rfind(':');
  return a == std::string::npos || b == std::string::npos || b < a + 3 ? "127.0.0.1" : endpoint.substr(a + 3, b - a - 3);
}

namespace {

// The configured endpoint, else the one of the last run (so surviving tasks
// find us again), else a new port on the client host.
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

}  // namespace

ServerSockets::ServerSockets(zmq::context_t& context, const ServerConfig& config)
    : clients(context, zmq::socket_type::router), workers(context, zmq::socket_type::router) {
  if (!config.insecure) {
    keys = wire::readKeyPair(config.keys, "server");
    wire::readAllowedKeys(config.clients);  // refuse to start without the folder
    zap = std::make_unique<ZapAuthenticator>(context, config.clients);
  } else {
    spdlog::warn("--insecure: no encryption and no client authentication; use it for a loopback demo only");
  }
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
}

void ServerSockets::bind(const ServerConfig& config, JobStore& store) {
  clients.bind(config.listen);
  clientEndpoint = clients.get(zmq::sockopt::last_endpoint);
  workerBound = bindWorkerSocket(workers, config, store, clientEndpoint);
  workerEndpoint = config.workerEndpoint.empty() ? workerBound : config.workerEndpoint;
}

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

}  // namespace scheduler
