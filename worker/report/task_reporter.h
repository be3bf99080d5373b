// farm-render's voice to farm-scheduler: on world rank 0 only, a thread that
// does ZeroMQ and nothing else (the main thread keeps every MPI call, as
// funneled MPI requires). It says hello, beats every interval, forwards the
// latest progress (at most a few times a second), and at the end sends the
// result or the failure and waits for the scheduler's answer.
//
// The scheduler answers each message. Its Stop ("this attempt must end": the
// task was cancelled, or another attempt replaced this one) ends the process
// at once; mpirun then ends the other ranks. While the scheduler is away (a
// restart), ZeroMQ reconnects by itself and the reporter keeps resending the
// result for a while; the output is written atomically either way, so a
// restarted scheduler that missed the result still finds it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "farm/core/progress.h"

namespace worker {

struct ReportTarget {
  std::string endpoint;         // e.g. tcp://127.0.0.1:5556
  std::string serverPublicKey;  // Z85; empty: no CURVE (the scheduler runs --insecure)
  std::string taskId;           // "JOB/INDEX"
  int attempt = 0;
  std::string token;            // the attempt's secret (from VOLFARM_REPORT_TOKEN)
  double heartbeatSeconds = 2;
  double resultWaitSeconds = 10;  // how long the result is resent without an answer
  int ranks = 1;                  // of the run, and the nodes they are on (rank 0's first): for the hello
  std::vector<std::string> nodes;
};

// Exit code of a process the scheduler told to stop.
constexpr int kStoppedByScheduler = 5;

class TaskReporter {
 public:
  explicit TaskReporter(ReportTarget target);  // connects and says hello
  ~TaskReporter();                             // stops the thread
  TaskReporter(const TaskReporter&) = delete;
  TaskReporter& operator=(const TaskReporter&) = delete;

  void progress(const farm::Progress& p);  // the latest is sent; never blocks on the network
  // Both block until the scheduler answers, or resultWaitSeconds pass (false).
  // `accuracy`: the run's estimated error (farm::accuracyTag), "" without.
  bool result(const std::string& output, int done, double seconds, const std::string& accuracy = "");
  bool failure(const std::string& message);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace worker
