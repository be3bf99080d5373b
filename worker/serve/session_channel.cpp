#include "worker/serve/session_channel.h"

#include <unistd.h>

#include <spdlog/spdlog.h>

#include <chrono>

#include "proto/curve_keys.h"
#include "proto/wire.h"

namespace worker {

namespace pb = volfarm::wire;

namespace {

double wallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string hostName() {
  char buf[256] = {};
  return ::gethostname(buf, sizeof buf - 1) == 0 ? buf : "?";
}

}  // namespace

SessionChannel::SessionChannel(SessionTarget target)
    : target_(std::move(target)), socket_(context_, zmq::socket_type::dealer), lastHeard_(wallSeconds()) {
  socket_.set(zmq::sockopt::linger, 0);
  socket_.set(zmq::sockopt::reconnect_ivl, 100);
  socket_.set(zmq::sockopt::reconnect_ivl_max, 2000);
  if (!target_.serverPublicKey.empty())
    wire::makeCurveClient(socket_, target_.serverPublicKey, wire::generateCurveKeyPair());
  socket_.connect(target_.endpoint);
}

pb::SessionMessage SessionChannel::message() {
  pb::SessionMessage m;
  m.set_protocol_version(wire::kProtocolVersion);
  m.set_session_id(target_.sessionId);
  m.set_token(target_.token);
  m.set_seq(seq_++);
  return m;
}

void SessionChannel::send(const pb::SessionMessage& m) {
  const std::string bytes = wire::encode(m);
  (void)socket_.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
}

void SessionChannel::beat(const std::string& runningTask, int tasksDone, uint64_t heldBytes) {
  pb::SessionMessage m = message();
  pb::SessionBeat& b = *m.mutable_beat();
  b.set_pid(int(::getpid()));
  b.set_host(hostName());
  b.set_ranks(target_.ranks);
  b.set_running_task(runningTask);
  b.set_tasks_done(tasksDone);
  b.set_held_bytes(heldBytes);
  send(m);
}

std::optional<pb::SessionControl> SessionChannel::receive(double seconds) {
  const double until = wallSeconds() + seconds;
  for (;;) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    const double left = until - wallSeconds();
    zmq::poll(&item, 1, std::chrono::milliseconds(std::max(0, int(left * 1000))));
    zmq::message_t reply;
    while (socket_.recv(reply, zmq::recv_flags::dontwait)) {
      pb::SessionControl c;
      if (auto refusal = wire::decode(reply.data(), reply.size(), 64 << 20, c)) {
        spdlog::warn("session: unreadable message from the scheduler: {}", refusal->message);
        continue;
      }
      lastHeard_ = wallSeconds();
      if (c.has_task() || c.has_end()) return c;
    }
    if (wallSeconds() >= until) return std::nullopt;
  }
}

bool SessionChannel::taskEnd(const std::string& task, int exitCode, double taskSeconds, double seconds) {
  pb::SessionMessage m = message();
  pb::SessionTaskEnd& e = *m.mutable_task_end();
  e.set_task(task);
  e.set_exit_code(exitCode);
  e.set_seconds(taskSeconds);
  const double until = wallSeconds() + seconds;
  while (wallSeconds() < until) {
    send(m);
    const double resendAt = std::min(until, wallSeconds() + 0.5);
    while (wallSeconds() < resendAt) {
      zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(std::max(1, int((resendAt - wallSeconds()) * 1000))));
      zmq::message_t reply;
      while (socket_.recv(reply, zmq::recv_flags::dontwait)) {
        pb::SessionControl c;
        if (wire::decode(reply.data(), reply.size(), 64 << 20, c)) continue;
        lastHeard_ = wallSeconds();
        if (c.seq() == m.seq()) return true;
      }
    }
  }
  return false;
}

double SessionChannel::silentSeconds() const { return wallSeconds() - lastHeard_; }

}  // namespace worker
