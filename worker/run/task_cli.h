// farm-render's options for a task of a job (what farm-scheduler passes; a
// user may pass them too): one segment of a video, some time steps of a
// samples job, a data root, and the scheduler to report to.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "farm/job/job_parser.h"
#include "worker/jobs/job_runner.h"
#include "worker/jobs/pilot_memory.h"
#include "worker/report/task_reporter.h"

namespace worker {

struct TaskCli {
  std::string frames, timesteps, segment = "h264", dataRoot;
  std::string report, reportTask, reportServerKey;
  int reportAttempt = 0;
  double reportInterval = 2;
  bool preview = true;  // --no-preview: no live preview with the reports
};

void addTaskOptions(CLI::App& app, TaskCli& cli);

// The options whose values differ between the tasks of one job (what a warm
// session's kept pilot must not depend on, pilot_memory.h): farm-render's
// output (-o, --output) and all that addTaskOptions adds but --data-root,
// which shapes what the job reads. Read from the options themselves, so that
// a new task option is one of them.
std::vector<OptionName> perTaskOptions();

// How the job file is read: --data-root confines and resolves dataset paths.
farm::ParseOptions parseOptionsOf(const TaskCli& cli);

// --timesteps narrows the job's time steps, --frames becomes the options'
// span. Throws std::invalid_argument with what is wrong.
TaskOptions applyTaskOptions(const TaskCli& cli, farm::JobSpec& job);

// "A-B" or "A" -> {A, B}; throws std::invalid_argument naming `what`.
std::pair<int, int> parseIndexRange(const std::string& text, const char* what);

// With --report (on world rank 0 only): a reporter whose progress and failure
// observers are hooked into `options` and the rank's failure path; else null.
// `nodes`: the nodes of the run's ranks (rank 0's first), `ranks` how many, for the hello.
std::unique_ptr<TaskReporter> startReporting(const TaskCli& cli, TaskOptions& options, int ranks,
                                             const std::vector<std::string>& nodes);
// Sends the result (exit code 0) or the failure (else), and waits for the answer.
// `accuracy`: what TaskOptions::accuracy heard ("" when nothing).
void finishReporting(TaskReporter& reporter, int exitCode, const std::string& output, double seconds,
                     const std::string& accuracy = "");

}  // namespace worker
