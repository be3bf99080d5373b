#include "worker/run/task_cli.h"

#include <cstdlib>
#include <map>
#include <memory>

#include "farm/animation/keyframe_timeline.h"
#include "worker/run/failure.h"

namespace worker {

void addTaskOptions(CLI::App& app, TaskCli& cli) {
  app.add_option("--frames", cli.frames,
                 "video: render frames A-B only (0-based, inclusive) of the job's timeline, as a segment");
  app.add_option("--segment", cli.segment, "codec of a --frames segment: h264 (playable), lossless (RGB H.264 at qp 0) or raw (yuv420p, the final encoder's input)");
  app.add_option("--timesteps", cli.timesteps, "samples: render time steps A-B only (dataset step numbers)");
  app.add_option("--data-root", cli.dataRoot,
                 "resolve dataset paths against DIR and refuse those that leave it (absolute, '..', symlinks)");
  app.add_option("--report", cli.report, "farm-scheduler's worker endpoint: rank 0 reports there (tcp://HOST:PORT)");
  app.add_option("--report-task", cli.reportTask, "with --report: the task, JOB/INDEX");
  app.add_option("--report-attempt", cli.reportAttempt, "with --report: the attempt number");
  app.add_option("--report-server-key", cli.reportServerKey, "with --report: the scheduler's CURVE public key (Z85)");
  app.add_option("--report-interval", cli.reportInterval, "with --report: seconds between heartbeats");
  app.add_flag("!--no-preview", cli.preview,
               "with --report: send no live preview (a small PNG of the latest finished frame, at most once a second)");
}

std::vector<OptionName> perTaskOptions() {
  CLI::App app;
  TaskCli cli;
  const size_t own = app.get_options().size();  // --help
  addTaskOptions(app, cli);
  std::vector<OptionName> out = {{"-o", true}, {"--output", true}};
  const std::vector<CLI::Option*> all = app.get_options();
  for (size_t i = own; i < all.size(); ++i)
    for (const std::string& name : all[i]->get_lnames())
      if (name != "data-root") out.push_back({"--" + name, all[i]->get_items_expected_min() > 0});
  return out;
}

farm::ParseOptions parseOptionsOf(const TaskCli& cli) {
  farm::ParseOptions o;
  o.dataRoot = cli.dataRoot;
  return o;
}

std::pair<int, int> parseIndexRange(const std::string& text, const char* what) {
  const size_t dash = text.find('-', 1);
  auto number = [&](const std::string& s) {
    char* end = nullptr;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (s.empty() || *end != 0 || v < 0 || v > 100000000)
      throw std::invalid_argument(std::string(what) + " '" + text + "': expected A-B with 0 <= A <= B");
    return int(v);
  };
  const int a = number(text.substr(0, dash));
  const int b = dash == std::string::npos ? a : number(text.substr(dash + 1));
  if (b < a) throw std::invalid_argument(std::string(what) + " '" + text + "': the range ends before it starts");
  return {a, b};
}

TaskOptions applyTaskOptions(const TaskCli& cli, farm::JobSpec& job) {
  TaskOptions o;
  const std::map<std::string, farm::VideoFileKind> segments = {{"h264", farm::VideoFileKind::Segment},
                                                                {"lossless", farm::VideoFileKind::LosslessSegment},
                                                                {"raw", farm::VideoFileKind::RawSegment}};
  const auto segment = segments.find(cli.segment);
  if (segment == segments.end())
    throw std::invalid_argument("--segment " + cli.segment + ": expected h264, lossless or raw");
  if (!cli.frames.empty()) {
    if (job.kind != farm::JobKind::Video) throw std::invalid_argument("--frames applies to video jobs only");
    const auto [a, b] = parseIndexRange(cli.frames, "--frames");
    const int count = farm::videoFrameCount(job.video);
    if (b >= count)
      throw std::invalid_argument("--frames " + cli.frames + ": the video has frames 0-" + std::to_string(count - 1));
    o.frames = {a, b, segment->second};
  }
  if (!cli.timesteps.empty()) {
    if (job.kind != farm::JobKind::Samples) throw std::invalid_argument("--timesteps applies to samples jobs only");
    const auto [a, b] = parseIndexRange(cli.timesteps, "--timesteps");
    // The sample layout checks them against the dataset and the job's own range.
    const int jobFirst = job.samples.firstTimestep, jobLast = job.samples.lastTimestep;
    if (a < jobFirst || (jobLast >= 0 && b > jobLast))
      throw std::invalid_argument("--timesteps " + cli.timesteps + " is outside the job's time steps");
    o.jobFirstTimestep = jobFirst;
    o.jobLastTimestep = jobLast;
    job.samples.firstTimestep = a;
    job.samples.lastTimestep = b;
  }
  return o;
}

std::unique_ptr<TaskReporter> startReporting(const TaskCli& cli, TaskOptions& options, int ranks,
                                             const std::vector<std::string>& nodes) {
  if (cli.report.empty()) return nullptr;
  ReportTarget t;
  t.ranks = ranks;
  t.nodes = nodes;
  t.endpoint = cli.report;
  t.serverPublicKey = cli.reportServerKey;
  t.taskId = cli.reportTask;
  t.attempt = cli.reportAttempt;
  if (const char* token = std::getenv("VOLFARM_REPORT_TOKEN")) t.token = token;
  t.heartbeatSeconds = cli.reportInterval;
  auto reporter = std::make_unique<TaskReporter>(t);
  TaskReporter* r = reporter.get();
  options.progress = [r](const farm::Progress& p) { r->progress(p); };
  if (cli.preview) {
    auto throttle = std::make_shared<PreviewThrottle>([r](int index, farm::ImageRGB8 small) { r->preview(index, std::move(small)); });
    options.frameDone = FrameDoneCallback([throttle](bool last) { return throttle->due(last); },
                                          [throttle](int index, const farm::ImageRGB8& frame, bool last) {
                                            throttle->frameDone(index, frame, last);
                                          });
  }
  setFailureObserver([r](const std::string& what) { r->failure(what); });
  return reporter;
}

void finishReporting(TaskReporter& reporter, int exitCode, const std::string& output, double seconds,
                     const std::string& accuracy) {
  setFailureObserver(nullptr);
  if (exitCode == 0)
    reporter.result(output, 0, seconds, accuracy);
  else
    reporter.failure("farm-render refused the task (exit code " + std::to_string(exitCode) + "; see the task log)");
}

}  // namespace worker
