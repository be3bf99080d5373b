// farm-client's line to the scheduler: a DEALER socket (CURVE unless
// --insecure), requests tagged with ids so that a late answer to an earlier
// request is never taken for this one, and a socket monitor so that a
// refused key or a failed handshake is reported in words instead of a silent
// timeout.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "client/client_config.h"
#include "proto/volfarm.pb.h"

namespace client {

// The server did not answer, or refused us before any answer.
class ConnectionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Connection {
 public:
  explicit Connection(const ClientConfig& config);  // throws ConnectionError (keys)
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Sends (setting version and request id) and returns its id.
  uint64_t send(volfarm::wire::ClientRequest& request);
  // The next reply to `requestId` within `seconds`; false on timeout. Throws
  // ConnectionError when the handshake fails.
  bool receive(uint64_t requestId, volfarm::wire::ServerReply& reply, double seconds);
  // send + receive, resending the same request (same id) up to `tries` times.
  volfarm::wire::ServerReply call(volfarm::wire::ClientRequest& request, int tries = 1);

  const ClientConfig& config() const { return config_; }

 private:
  struct State;
  ClientConfig config_;
  std::unique_ptr<State> state_;
};

}  // namespace client
