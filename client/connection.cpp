#include "client/connection.h"

#include <sodium.h>

#include <chrono>
#include <cstring>
#include <zmq.hpp>

#include "proto/curve_keys.h"
#include "proto/wire.h"

namespace client {

namespace pb = volfarm::wire;
using Clock = std::chrono::steady_clock;

struct Connection::State {
  zmq::context_t context{1};
  zmq::socket_t socket{context, zmq::socket_type::dealer};
  zmq::socket_t monitor{context, zmq::socket_type::pair};
  uint64_t nextId = 0;

  // A handshake failure on the monitor, in words ("" for other events).
  std::string monitorProblem(const ClientConfig& config) {
    zmq::message_t event, address;
    if (!monitor.recv(event, zmq::recv_flags::dontwait)) return "";
    if (monitor.get(zmq::sockopt::rcvmore)) (void)monitor.recv(address);
    if (event.size() < 6) return "";
    uint16_t id;
    uint32_t value;
    std::memcpy(&id, event.data(), 2);
    std::memcpy(&value, static_cast<const char*>(event.data()) + 2, 4);
    const std::string where = config.server;
    if (id == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH)
      return where + " refused this client's key (status " + std::to_string(value) +
             "): the server's operator must put its public key (" + (config.key.empty() ? "client.pub" : config.key + "/client.pub") +
             ") into the server's clients folder";
    if (id == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL || id == ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL)
      return "the handshake with " + where + " failed (" +
             (config.insecure ? std::string("this client runs --insecure: does the server use CURVE?")
                              : std::string("is --server-key the server's public key? does the server run --insecure?")) +
             ")";
    return "";
  }
};

Connection::Connection(const ClientConfig& config) : config_(config), state_(std::make_unique<State>()) {
  if (sodium_init() < 0) throw ConnectionError("libsodium does not start");
  randombytes_buf(&state_->nextId, sizeof state_->nextId);
  state_->nextId &= 0xffffffffffffULL;
  zmq::socket_t& s = state_->socket;
  s.set(zmq::sockopt::linger, 0);
  if (!config.insecure) {
    if (config.serverKey.empty() || config.key.empty())
      throw ConnectionError("give --server-key FILE (the server's server.pub) and --key DIR (farm-client keygen DIR), "
                            "or put them into the config file; --insecure only against an --insecure server");
    try {
      wire::makeCurveClient(s, wire::readPublicKey(config.serverKey), wire::readKeyPair(config.key, "client"));
    } catch (const std::exception& e) {
      throw ConnectionError(e.what());
    }
  }
  const std::string monitorAddress = "inproc://monitor-" + std::to_string(state_->nextId);
  zmq_socket_monitor(s.handle(), monitorAddress.c_str(),
                     ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                         ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL);
  state_->monitor.connect(monitorAddress);
  try {
    s.connect(config.server);
  } catch (const zmq::error_t& e) {
    throw ConnectionError("cannot use the server address '" + config.server + "': " + e.what());
  }
}

Connection::~Connection() = default;

uint64_t Connection::send(pb::ClientRequest& request) {
  request.set_protocol_version(wire::kProtocolVersion);
  if (request.request_id() == 0) request.set_request_id(++state_->nextId);
  const std::string bytes = wire::encode(request);
  state_->socket.send(zmq::buffer(bytes), zmq::send_flags::none);
  return request.request_id();
}

bool Connection::receive(uint64_t requestId, pb::ServerReply& reply, double seconds) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return false;
    zmq::pollitem_t items[] = {{state_->socket.handle(), 0, ZMQ_POLLIN, 0}, {state_->monitor.handle(), 0, ZMQ_POLLIN, 0}};
    zmq::poll(items, 2, std::min(left, std::chrono::milliseconds(200)));
    if (items[1].revents & ZMQ_POLLIN) {
      const std::string problem = state_->monitorProblem(config_);
      if (!problem.empty()) throw ConnectionError(problem);
    }
    if (!(items[0].revents & ZMQ_POLLIN)) continue;
    zmq::message_t m;
    if (!state_->socket.recv(m, zmq::recv_flags::dontwait)) continue;
    pb::ServerReply r;
    if (const auto refusal = wire::decode(m.data(), m.size(), size_t(1) << 30, r))
      throw ConnectionError("the server's answer is unreadable: " + refusal->message);
    if (r.request_id() != requestId) continue;  // a late answer to an earlier request
    reply = std::move(r);
    return true;
  }
}

pb::ServerReply Connection::call(pb::ClientRequest& request, int tries) {
  pb::ServerReply reply;
  for (int i = 0; i < tries; ++i) {
    const uint64_t id = send(request);
    if (receive(id, reply, config_.timeout)) return reply;
  }
  throw ConnectionError("no answer from " + config_.server + " within " + std::to_string(int(config_.timeout)) +
                        " s (is farm-scheduler running there?)");
}

}  // namespace client
