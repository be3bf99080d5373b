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

#include "farm/image/image_io.h"
#include "proto/curve_keys.h"
#include "proto/wake_fd.h"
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
  farm::Progress lastProgress_;            // what a preview's message repeats
  std::optional<std::pair<int, farm::ImageRGB8>> preview;  // not sent yet
  std::optional<pb::WorkerMessage> final;  // the result or the failure, until answered
  bool finalAnswered = false;
  // Wakes the thread from its poll at once: a result to send, or the end (a
  // warm session's tiny task would wait out the poll's timeout twice).
  wire::WakeFd wake;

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
      zmq::pollitem_t items[] = {{socket.handle(), 0, ZMQ_POLLIN, 0}, {nullptr, wake.fd(), ZMQ_POLLIN, 0}};
      zmq::poll(items, wake.fd() >= 0 ? 2 : 1, std::chrono::milliseconds(50));
      if (wake.fd() >= 0 && (items[1].revents & ZMQ_POLLIN)) wake.drain();
      zmq::message_t reply;
      while (socket.recv(reply, zmq::recv_flags::dontwait)) handle(reply);
      std::unique_lock<std::mutex> lock(mutex);
      if (stopping) return;
      const auto now = Clock::now();
      if (preview || (progress && now - lastProgress >= kProgressInterval)) {
        if (progress) lastProgress_ = *progress, progress.reset();
        if (preview) {
          sendPreview(socket, lock);
        } else {
          pb::WorkerMessage m = message();
          setProgress(*m.mutable_progress(), lastProgress_);
          send(socket, m);
        }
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

  static void setProgress(pb::TaskProgress& p, const farm::Progress& from) {
    p.set_stage(from.stage);
    p.set_done(from.done);
    p.set_total(from.total);
    p.set_elapsed_seconds(from.elapsedSeconds);
    p.set_eta_seconds(from.etaSeconds);
  }

  // The PNG is encoded without the lock: the render thread may hand on the next one meanwhile.
  void sendPreview(zmq::socket_t& socket, std::unique_lock<std::mutex>& lock) {
    auto [index, image] = std::move(*preview);
    preview.reset();
    const farm::Progress with = lastProgress_;
    lock.unlock();
    std::vector<unsigned char> png;
    try {
      png = farm::encodePng(image);
    } catch (const std::exception& e) {
      spdlog::warn("report: no preview of frame {}: {}", index, e.what());
    }
    lock.lock();
    if (png.empty()) return;
    pb::WorkerMessage m = message();
    pb::TaskProgress& p = *m.mutable_progress();
    setProgress(p, with);
    pb::FramePreview& f = *p.mutable_preview();
    f.set_index(index);
    f.set_width(image.width);
    f.set_height(image.height);
    f.set_png(png.data(), png.size());
    send(socket, m);
  }

  bool sendFinal(pb::WorkerMessage m, double waitSeconds) {
    std::unique_lock<std::mutex> lock(mutex);
    m.set_seq(nextSeq++);
    final = std::move(m);
    finalAnswered = false;
    wake.signal();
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
  state_->wake.signal();
  state_->thread.join();
}

// Both wake the reporting thread: a due message goes now, not at its next poll
// (the first finished frame is the latency a user waits for).
void TaskReporter::progress(const farm::Progress& p) {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->progress = p;
  }
  state_->wake.signal();
}

void TaskReporter::preview(int index, farm::ImageRGB8 small) {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->preview.emplace(index, std::move(small));
  }
  state_->wake.signal();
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
