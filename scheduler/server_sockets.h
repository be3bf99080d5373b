// farm-scheduler's two ROUTER sockets, bound and secured: the client socket
// (CURVE, clients' keys allowed by the ZAP handler) and the worker socket
// (CURVE, any key: tasks prove themselves by their token).
#pragma once

#include <memory>
#include <string>
#include <zmq.hpp>

#include "proto/curve_keys.h"
#include "scheduler/job_store.h"
#include "scheduler/server_config.h"
#include "scheduler/zap_authenticator.h"

namespace scheduler {

struct ServerSockets {
  // Reads the keys (refuses to start without them or the clients' folder)
  // and secures both sockets.
  ServerSockets(zmq::context_t& context, const ServerConfig& config);
  // Binds --listen, then the worker endpoint (--worker-listen, else the one
  // of the last run, kept in the store, else a new port on the client host).
  void bind(const ServerConfig& config, JobStore& store);

  wire::CurveKeyPair keys;                // empty with --insecure
  std::unique_ptr<ZapAuthenticator> zap;  // before the sockets: it answers their handshakes
  zmq::socket_t clients, workers;
  std::string clientEndpoint;
  std::string workerBound;     // where the worker socket listens
  std::string workerEndpoint;  // what tasks dial (--worker-endpoint, else workerBound)
};

// The host of a tcp:// endpoint (127.0.0.1 when it names none).
std::string hostOf(const std::string& endpoint);

// Tasks on other nodes (Slurm's, or --hosts) dial the worker endpoint from
// there: a loopback address is this machine's alone. Warns when it is one.
void warnIfWorkersCannotReach(const std::string& endpoint, const ServerConfig& config);

}  // namespace scheduler
