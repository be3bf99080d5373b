#include "worker/report/task_reporter.h"

#include <unistd.h>

#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <optional>
#include <thread>
#include <zmq.hpp>

#include "proto/curve_keys.h"
#include "proto/wire.h"

namespace worker {

namespace pb = volfarm::wire;
using Clock = std::chrono::steady_clock;

namespace {

constexpr auto kProgressInterval = std::chrono::milliseconds(250);
constexpr auto kFinalResend = std::chrono::seconds(1);

std::string hostName() {
  char buf[256] = {};
  return ::gethostname(buf, sizeof buf - 1) == 0 ? buf : "?";
}

}  // namespace

struct TaskReporter::State {
  ReportTarget target;
  zmq::context_t context{1};
  std::thread thread;
  std::mutex mutex;
  std::condition_variable answered;
  bool stopping = false;
  uint64_t nextSeq = 1;
  std::optional<farm::Progress> progress;  // not sent yet
  std::optional<pb::WorkerMessage> final;  // the result or the failure, until answered
  bool finalAnswered = false;

  pb::WorkerMessage message() {
    pb::WorkerMessage m;
    m.set_protocol_version(wire::kProtocolVersion);
    m.set_task_id(target.taskId);
    m.set_attempt(target.attempt);
    m.set_token(target.token);
    m.set_seq(nextSeq++);
    return m;
  }

  static void send(zmq::socket_t& socket, const pb::WorkerMessage& m) {
    const std::string bytes = wire::encode(m);
    // Never block rendering on the network: what cannot be queued now is
    // dropped (beats and progress come again; the final message is resent).
    (void)socket.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
  }

  void handle(const zmq::message_t& reply) {
    pb::SchedulerMessage m;
    if (auto refusal = wire::decode(reply.data(), reply.size(), 1 << 20, m)) {
      spdlog::warn("report: unreadable answer from the scheduler: {}", refusal->message);
      return;
    }
    if (m.has_stop()) {
      std::fprintf(stderr, "farm-render: the scheduler stopped task %s attempt %d: %s\n", target.taskId.c_str(),
                   target.attempt, m.stop().reason().c_str());
      std::fflush(stderr);
      std::_Exit(kStoppedByScheduler);
    }
    if (m.has_error()) spdlog::warn("report: the scheduler refused a message: {}", m.error().message());
    if (m.has_assignment() && m.assignment().heartbeat_seconds() > 0)
      target.heartbeatSeconds = m.assignment().heartbeat_seconds();
    std::lock_guard<std::mutex> lock(mutex);
    if (final && m.seq() == final->seq()) {
      finalAnswered = true;
      answered.notify_all();
    }
  }

  void run() {
    zmq::socket_t socket(context, zmq::socket_type::dealer);
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::reconnect_ivl, 100);
    socket.set(zmq::sockopt::reconnect_ivl_max, 2000);
    if (!target.serverPublicKey.empty()) wire::makeCurveClient(socket, target.serverPublicKey, wire::generateCurveKeyPair());
    socket.connect(target.endpoint);
    {
      std::lock_guard<std::mutex> lock(mutex);
      pb::WorkerMessage hello = message();
      hello.mutable_hello()->set_pid(int(::getpid()));
      hello.mutable_hello()->set_host(hostName());
      hello.mutable_hello()->set_ranks(target.ranks);
      for (const std::string& n : target.nodes) hello.mutable_hello()->add_nodes(n);
      send(socket, hello);
    }
    auto nextBeat = Clock::now();
    auto lastProgress = Clock::now() - kProgressInterval;
    auto nextFinal = Clock::now();
    for (;;) {
      zmq::pollitem_t item{socket.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(50));
      zmq::message_t reply;
      while (socket.recv(reply, zmq::recv_flags::dontwait)) handle(reply);
      std::lock_guard<std::mutex> lock(mutex);
      if (stopping) return;
      const auto now = Clock::now();
      if (progress && now - lastProgress >= kProgressInterval) {
        pb::WorkerMessage m = message();
        pb::TaskProgress& p = *m.mutable_progress();
        p.set_stage(progress->stage);
        p.set_done(progress->done);
        p.set_total(progress->total);
        p.set_elapsed_seconds(progress->elapsedSeconds);
        p.set_eta_seconds(progress->etaSeconds);
        send(socket, m);
        progress.reset();
        lastProgress = now;
      }
      if (final && !finalAnswered && now >= nextFinal) {
        send(socket, *final);
        nextFinal = now + kFinalResend;
      }
      if (now >= nextBeat) {
        pb::WorkerMessage m = message();
        m.mutable_heartbeat();
        send(socket, m);
        nextBeat = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(target.heartbeatSeconds));
      }
    }
  }

  bool sendFinal(pb::WorkerMessage m, double waitSeconds) {
    std::unique_lock<std::mutex> lock(mutex);
    m.set_seq(nextSeq++);
    final = std::move(m);
    finalAnswered = false;
    return answered.wait_for(lock, std::chrono::duration<double>(waitSeconds), [&] { return finalAnswered; });
  }
};

TaskReporter::TaskReporter(ReportTarget target) : state_(std::make_unique<State>()) {
  state_->target = std::move(target);
  state_->thread = std::thread([s = state_.get()] {
    try {
      s->run();
    } catch (const std::exception& e) {
      spdlog::error("report: the reporting thread stopped: {}", e.what());
    }
  });
}

TaskReporter::~TaskReporter() {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->stopping = true;
  }
  state_->thread.join();
}

void TaskReporter::progress(const farm::Progress& p) {
  std::lock_guard<std::mutex> lock(state_->mutex);
  state_->progress = p;
}

bool TaskReporter::result(const std::string& output, int done, double seconds, const std::string& accuracy) {
  pb::WorkerMessage m;
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    m = state_->message();
  }
  pb::TaskResult& r = *m.mutable_result();
  r.set_output(output);
  r.set_done(done);
  r.set_seconds(seconds);
  r.set_accuracy(accuracy);
  return state_->sendFinal(std::move(m), state_->target.resultWaitSeconds);
}

bool TaskReporter::failure(const std::string& message) {
  pb::WorkerMessage m;
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    m = state_->message();
  }
  m.mutable_failure()->set_message(message);
  return state_->sendFinal(std::move(m), std::min(2.0, state_->target.resultWaitSeconds));
}

}  // namespace worker
