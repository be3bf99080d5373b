// A warm session's line to farm-scheduler, on world rank 0's main thread
// (only while no task runs: a task reports on its own reporter, task_reporter.h):
// beats with the session's state, the tasks it is given, and each task's end.
#pragma once

#include <optional>
#include <string>

#include <zmq.hpp>

#include "proto/volfarm.pb.h"

namespace worker {

struct SessionTarget {
  std::string endpoint;         // the scheduler's session endpoint
  std::string serverPublicKey;  // Z85; empty: no CURVE (--insecure)
  int64_t sessionId = 0;
  std::string token;            // VOLFARM_SESSION_TOKEN
  int ranks = 1;
};

class SessionChannel {
 public:
  explicit SessionChannel(SessionTarget target);
  // State now; "" when idle. Never blocks on the network.
  void beat(const std::string& runningTask, int tasksDone, uint64_t heldBytes);
  // The next control message within `seconds`, if any (acks are taken here too).
  std::optional<volfarm::wire::SessionControl> receive(double seconds);
  // Sends the end of a task and waits (resending) for the answer; false after `seconds`.
  bool taskEnd(const std::string& task, int exitCode, double taskSeconds, double seconds);
  // Seconds since the scheduler last answered.
  double silentSeconds() const;

 private:
  volfarm::wire::SessionMessage message();
  void send(const volfarm::wire::SessionMessage& m);
  SessionTarget target_;
  zmq::context_t context_{1};
  zmq::socket_t socket_;
  uint64_t seq_ = 1;
  double lastHeard_ = 0;
};

}  // namespace worker
