#include "scheduler/dispatcher.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "farm/animation/keyframe_timeline.h"
#include "farm/core/atomic_file.h"
#include "farm/job/job_parser.h"
#include "proto/file_digest.h"
#include "proto/wire.h"
#include "scheduler/job_status.h"
#include "scheduler/process_session.h"
#include "scheduler/segment_form.h"
#include "scheduler/sessions/session_budget.h"
#include "scheduler/task_accuracy.h"

namespace scheduler {

namespace fs = std::filesystem;
namespace pb = volfarm::wire;

namespace {

constexpr double kStopGrace = 3;        // SIGTERM (scancel) before SIGKILL
constexpr double kProgressWriteEvery = 2;  // seconds between progress writes to the database
constexpr double kCapacityEvery = 5;       // seconds between asks of what the nodes left take
// A following assembly (--assembly-overlap) waits for its next segment while
// its job's alive file (touched every kAliveEvery s while the scheduler runs)
// is younger than kFollowSeconds; then it ends with kAssemblyGaveUp, and is
// started again if a scheduler is there: one whose scheduler is gone for good
// does not wait for ever, and a long chunk or queue costs it nothing.
constexpr double kFollowSeconds = 120;
constexpr double kAliveEvery = 10;
constexpr int kAssemblyGaveUp = 3;  // farm-assemble's exit code then
const char* const kAliveFile = "tasks/assembly.alive";

// --segment of a video's render task: its frame size from the job, the room from the job folder's file system.
std::string segmentCodecOf(const JobRow& job, const TaskRow& t, const ServerConfig& config, const std::string& jobDir) {
  if (config.videoAssembly != "encode") return "h264";
  farm::ParseOptions options;
  options.checkFiles = false;  // accepted already; only the frame size is read
  const farm::JobSpec spec = farm::parseJobString(job.xml, job.fileName, config.dataRoot, options);
  std::error_code ec;
  const fs::space_info room = fs::space(jobDir, ec);
  const int frames = farm::videoFrameCount(spec.video);
  const std::string codec = segmentCodec(config.videoAssembly, spec.video.width, spec.video.height, frames,
                                         t.last - t.first + 1, sizeBytes(config.rawSegments), ec ? 0 : room.available);
  if (codec != "raw")
    spdlog::info("task {}: lossless segment ({} of raw frames for the job against --raw-segments {}, {} free)", t.id(),
                 rawFrameBytes(spec.video.width, spec.video.height, frames), config.rawSegments,
                 ec ? uintmax_t(0) : uintmax_t(room.available));
  return codec;
}

void touch(const fs::path& file) {
  std::ofstream(file, std::ios::app).close();
  std::error_code ec;
  fs::last_write_time(file, fs::file_time_type::clock::now(), ec);
}

// Removes a file or folder, and the hidden partial outputs a killed writer
// leaves beside it (".NAME.partial-PID...").
void removeOutput(const fs::path& out) {
  std::error_code ec;
  fs::remove_all(out, ec);
  const fs::path dir = out.parent_path();
  if (!fs::is_directory(dir, ec)) return;
  const std::string stem = "." + out.stem().string() + ".partial-", name = "." + out.filename().string() + ".partial-";
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string f = e.path().filename().string();
    if (f.rfind(stem, 0) == 0 || f.rfind(name, 0) == 0) fs::remove_all(e.path(), ec);
  }
}

// The lines of a task log that say why it failed (farm-render's own error
// lines first), at most a few.
std::string failureFromLog(const std::string& log) {
  const std::string tail = tailOfFile(log, 40, 16384);
  std::istringstream lines(tail);
  std::string line, found;
  for (int kept = 0; std::getline(lines, line);) {
    const bool telling = line.find("error") != std::string::npos || line.find("failed") != std::string::npos ||
                         line.find("refused") != std::string::npos || line.find("signal") != std::string::npos;
    if (telling && kept++ < 4) found += (found.empty() ? "" : " | ") + line;
  }
  return found.empty() ? tailOfFile(log, 2, 1024) : found;
}

pb::SchedulerMessage answer(uint64_t seq) {
  pb::SchedulerMessage m;
  m.set_protocol_version(wire::kProtocolVersion);
  m.set_seq(seq);
  return m;
}

// An accuracy estimate (farm-client estimate): one farm-render --estimate task
// whose result is the table, JSON when its name says so (job_plan.h).
bool isEstimate(const JobRow& job) { return job.kind == "estimate"; }
void estimateArguments(const JobRow& job, std::vector<std::string>& argv) {
  argv.push_back("--estimate");
  if (fs::path(job.result).extension() == ".json") argv.push_back("--json");
}

}  // namespace

Dispatcher::Dispatcher(const ServerConfig& config, JobStore& store, Launcher& render, Launcher& local)
    : config_(config), store_(store), render_(render), local_(local),
      hosts_(parseHosts(config.hosts), config.nodeQuarantine) {}

void Dispatcher::setWorkerEndpoint(const std::string& endpoint, const std::string& serverPublicKey) {
  workerEndpoint_ = endpoint;
  serverPublicKey_ = serverPublicKey;
}

std::string Dispatcher::jobFolder(int64_t job) const { return (fs::path(config_.outputRoot) / std::to_string(job)).string(); }
std::string Dispatcher::outputPath(const TaskRow& t) const { return (fs::path(jobFolder(t.job)) / t.output).string(); }
std::string Dispatcher::logPath(const TaskRow& t) const {
  return (fs::path(jobFolder(t.job)) / "tasks" / ("task-" + std::to_string(t.index) + ".log")).string();
}
bool Dispatcher::outputExists(const TaskRow& t) const {
  std::error_code ec;
  return fs::exists(outputPath(t), ec);
}

Launcher& Dispatcher::launcherOf(const std::string& id) { return local_.owns(id) ? local_ : render_; }

int Dispatcher::freeRanks() const {
  int used = 0;
  for (const auto& [id, l] : live_) used += l.ranks;
  return config_.ranks - used;
}

int Dispatcher::capacity(double now) {
  if (!hosts_.empty()) return std::min(config_.ranks, hosts_.capacity(now));
  const std::vector<std::string> lost = hosts_.lostNodes(now);
  if (lost.empty()) return config_.ranks;
  // What the nodes left take (Slurm: their CPUs), asked at most every few seconds.
  if (now - capacityAskedAt_ >= kCapacityEvery || lost != capacityLost_) {
    const int c = render_.capacity(lost);
    capacity_ = c < 0 ? config_.ranks : std::min(config_.ranks, c);
    capacityAskedAt_ = now;
    capacityLost_ = lost;
  }
  return capacity_;
}

std::string Dispatcher::liveNodes(const TaskRow& t) const {
  const auto l = live_.find(t.id());
  if (l == live_.end()) return "";
  if (!l->second.slots.empty()) return l->second.slots;
  std::string s;
  for (const std::string& n : l->second.nodes) s += (s.empty() ? "" : ",") + n;
  return s;
}

int Dispatcher::liveDone(const TaskRow& t) const {
  const auto l = live_.find(t.id());
  return l == live_.end() ? -1 : l->second.done;
}

std::set<int64_t> Dispatcher::takeChangedJobs() { return std::exchange(changed_, {}); }
std::set<int64_t> Dispatcher::takeEndedJobs() { return std::exchange(ended_, {}); }

bool Dispatcher::awaitsExit() const {
  for (const auto& [id, l] : live_)
    if (l.resultReceived || !l.failure.empty()) return true;
  return false;
}

void Dispatcher::writeJobFile(int64_t job) {
  const fs::path file = fs::path(jobFolder(job)) / "job.xml";
  if (fs::exists(file)) return;
  const std::optional<JobRow> row = store_.job(job);
  fs::create_directories(file.parent_path());
  farm::AtomicFile out(file.string());
  {
    std::ofstream f(out.tempPath(), std::ios::binary);
    f << row->xml;
    if (!f.flush()) throw std::runtime_error("cannot write " + file.string());
  }
  out.commit();
}

void Dispatcher::recover(double now) {
  for (const int64_t job : store_.completeRunningJobs()) finalizeJob(job, now);
  for (const JobRow& j : store_.jobs("", 1 << 30))
    if (j.state == State::Cancelled && fs::exists(jobFolder(j.id))) cancelledJobs_.insert(j.id);
  for (const TaskRow& t : store_.runningTasks()) {
    Live l;
    l.task = t;
    l.attempt = t.attempts;
    l.launchId = t.launchId;
    l.reports = t.kind == TaskKind::Render;
    l.ranks = l.reports ? t.ranks : 0;
    const size_t at = t.launchId.find('@');  // "local:PID:START@node1:2,node2:2": the slots it holds
    if (at != std::string::npos) {
      l.slots = t.launchId.substr(at + 1);
      const auto slots = parseHosts(l.slots);
      int ranks = 0;
      for (const auto& [node, n] : slots) l.nodes.push_back(node), ranks += n;
      l.ranks = ranks;
      hosts_.hold(t.id(), slots);
    }
    // Time to hear from it again: ZeroMQ redials within a second or two.
    l.deadline = now + std::max(config_.heartbeatTimeout, 2 * config_.heartbeatSeconds);
    live_[t.id()] = l;
    spdlog::info("task {} attempt {} was running ({}): following it again", t.id(), t.attempts,
                 t.launchId.empty() ? "launch unknown" : t.launchId);
  }
  // Launches that ended while we were away are judged by the next tick.
}

void Dispatcher::tick(double now) {
  now_ = now;
  // Poll every live launch, by launcher.
  std::map<Launcher*, std::vector<std::string>> ids;
  for (auto& [id, l] : live_)
    if (!l.launchId.empty()) ids[&launcherOf(l.launchId)].push_back(l.launchId);
  std::map<std::string, LaunchPoll> polls;
  for (auto& [launcher, list] : ids) {
    if (now - lastPoll_[launcher] < launcher->pollSeconds()) continue;
    lastPoll_[launcher] = now;
    try {
      for (auto& [k, v] : launcher->poll(list)) polls[k] = v;
    } catch (const std::exception& e) {
      spdlog::warn("{} launcher: cannot poll: {}", launcher->name(), e.what());
    }
  }
  std::vector<std::string> ended;
  for (auto& [id, l] : live_) {
    const auto p = l.launchId.empty() ? polls.end() : polls.find(l.launchId);
    if (p == polls.end()) {
      // No handle (the scheduler died mid-launch): only heartbeats tell.
      if (l.launchId.empty() && now > l.deadline) {
        judge(l, -1, false, now);
        ended.push_back(id);
      }
      continue;
    }
    const LaunchPoll& poll = p->second;
    if (poll.status == LaunchStatus::Exited || poll.status == LaunchStatus::Gone) {
      judge(l, poll.exitCode, poll.status == LaunchStatus::Exited, now);
      ended.push_back(id);
      continue;
    }
    if (poll.status == LaunchStatus::Pending) l.deadline = now + config_.startTimeout;  // Slurm's queue is not silence
    if (!l.stopReason.empty()) {
      if (l.killAt > 0 && now >= l.killAt) {
        spdlog::warn("task {}: still running {:.0f} s after stop: killing its processes", id, kStopGrace);
        launcherOf(l.launchId).kill(l.launchId);
        l.killAt = 0;
      }
    } else if (l.reports && now > l.deadline) {
      const std::string why = l.attached ? "no heartbeat for " + std::to_string(int(config_.heartbeatTimeout)) + " s"
                                         : "no word from farm-render within " +
                                               std::to_string(int(now - l.task.startedAt)) + " s of its start";
      spdlog::warn("task {} attempt {}: {}: stopping it", id, l.attempt, why);
      stopLive(l, why, now);
    }
  }
  for (const std::string& id : ended) {
    hosts_.give(id);
    live_.erase(id);
  }
  // Following assemblies wait while their job's alive file is touched.
  if (now - lastAliveTouch_ >= kAliveEvery) {
    lastAliveTouch_ = now;
    for (const auto& [id, l] : live_)
      if (const fs::path f = fs::path(jobFolder(l.task.job)) / kAliveFile; l.task.kind == TaskKind::Assemble && fs::exists(f))
        touch(f);  // made at the launch of one that follows
  }
  removeCancelledFolders();
  launchNext(now);
}

void Dispatcher::stopLive(Live& l, const std::string& reason, double now) {
  l.stopReason = reason;
  l.killAt = now + kStopGrace;
  if (!l.launchId.empty()) launcherOf(l.launchId).stop(l.launchId);
}

void Dispatcher::judge(Live& l, int exitCode, bool exitKnown, double now) {
  // One commit for the whole judgement (the attempt, the task, the job's end):
  // a tiny job's end costs one fsync, not four, and a crash leaves none half done.
  Transaction tx(store_.database());
  judgeInTransaction(l, exitCode, exitKnown, now);
  tx.commit();
}

void Dispatcher::judgeInTransaction(Live& l, int exitCode, bool exitKnown, double now) {
  const TaskRow& t = l.task;
  changed_.insert(t.job);
  if (l.stopReason == "cancelled") {
    store_.endAttempt(t.job, t.index, "cancelled", "", now);
    spdlog::info("task {} attempt {}: stopped (cancelled)", t.id(), l.attempt);
    return;
  }
  if (t.kind == TaskKind::Assemble && exitKnown && exitCode == kAssemblyGaveUp && l.stopReason.empty()) {
    taskFailed(l, "it waited for its next segment while no scheduler ran for " + std::to_string(int(kFollowSeconds)) +
                      " s: the assembly starts again", false, now);
    return;
  }
  // An unknown exit (not our child: we restarted) is judged by the output
  // alone: written atomically, it stands under its name only when complete.
  const bool exitedWell = exitKnown ? exitCode == 0 : true;
  if (l.stopReason.empty() && exitedWell && outputExists(t)) {
    store_.endAttempt(t.job, t.index, "done", "", now);
    store_.taskDone(t.job, t.index);
    spdlog::info("task {} ({} {}) attempt {}: done", t.id(), toString(t.kind), rangeText(t), l.attempt);
    if (store_.allTasksDone(t.job)) finalizeJob(t.job, now);
    return;
  }
  // A node lost under the attempt (a crash, a partition) is not the task's failure.
  if (l.reports) {
    const std::string lost = noteLostNodes(l, now);
    if (!lost.empty()) {
      std::string where = l.slots;
      for (const std::string& n : l.slots.empty() ? l.nodes : std::vector<std::string>{})
        where += (where.empty() ? "" : ",") + n;
      taskFailed(l, "attempt " + std::to_string(l.attempt) + (where.empty() ? "" : " on " + where) + ": " + lost +
                        "; retried on the nodes left", false, now);
      return;
    }
  }
  std::string error = l.stopReason;
  if (error.empty()) error = l.failure;
  if (error.empty() && exitedWell) error = "ended without its output " + t.output;
  if (error.empty()) error = failureFromLog(logPath(t));
  if (exitKnown && exitCode != 0) error += " (exit code " + std::to_string(exitCode) + ")";
  if (!exitKnown && l.stopReason.empty()) error = "ended while the scheduler was away, without its output: " + error;
  taskFailed(l, error, true, now);
}

// The part of a task's log that `attempt` wrote (the log holds every attempt).
std::string attemptLog(const std::string& path, int attempt) {
  const std::string tail = tailOfFile(path, 400, 65536);
  const size_t at = tail.rfind("attempt " + std::to_string(attempt) + " ===");
  return at == std::string::npos ? tail : tail.substr(at);
}

std::string Dispatcher::noteLostNodes(Live& l, double now) {
  if (l.stopReason == "cancelled") return "";
  Launcher& launcher = launcherOf(l.launchId);
  if (l.nodes.empty()) l.nodes = launcher.nodesOf(l.launchId);
  if (l.nodes.empty()) return "";
  const std::vector<Launcher::LostNode> lost = launcher.lostNodes(l.launchId, l.nodes, attemptLog(logPath(l.task), l.attempt));
  std::string text;
  for (const Launcher::LostNode& n : lost) {
    hosts_.markLost(n.node, now);
    text += (text.empty() ? "" : ", ") + n.node + " lost (" + n.why + ")";
    spdlog::warn("task {} attempt {}: node {} lost ({}): it takes no task for {:.0f} s", l.task.id(), l.attempt, n.node,
                 n.why, config_.nodeQuarantine);
  }
  return text;
}

void Dispatcher::taskFailed(Live& l, const std::string& error, bool counts, double now) {
  const TaskRow& t = l.task;
  store_.endAttempt(t.job, t.index, "failed", error, now);
  const int failures = t.failures + (counts ? 1 : 0);
  spdlog::warn("task {} attempt {} failed ({} of {}): {}", t.id(), l.attempt, failures, config_.maxAttempts, error);
  if (failures < config_.maxAttempts) {
    store_.requeueTask(t.job, t.index, error, counts);
    return;
  }
  const std::string range = rangeText(t);
  const std::string jobError = "task " + std::to_string(t.index) + " (" + toString(t.kind) +
                               (range.empty() ? "" : " " + range) + ") failed " + std::to_string(failures) +
                               " times; the last time: " + error;
  for (const TaskRow& other : store_.failTask(t.job, t.index, jobError, now)) {
    const auto o = live_.find(other.id());
    if (o != live_.end() && o->second.stopReason.empty()) stopLive(o->second, "cancelled", now);
  }
  ended_.insert(t.job);
  spdlog::error("job {} failed: {}", t.job, jobError);
  if (!config_.keepTaskOutputs)
    for (const TaskRow& task : store_.tasks(t.job))
      if (task.kind == TaskKind::Render && task.output.rfind("tasks/", 0) == 0) removeOutput(outputPath(task));
}

void Dispatcher::finalizeJob(int64_t job, double now) {
  const std::optional<JobRow> row = store_.job(job);
  if (!row) return;
  const fs::path result = fs::path(jobFolder(job)) / row->result;
  std::vector<JobStore::ResultFile> files;
  std::error_code ec;
  if (fs::is_directory(result, ec)) {
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(result))
      if (e.is_regular_file())
        files.push_back({fs::relative(e.path(), result).generic_string(), int64_t(e.file_size()), wire::sha256File(e.path().string())});
  } else {
    files.push_back({"", int64_t(fs::file_size(result)), wire::sha256File(result.string())});
  }
  store_.setResultFiles(job, files);
  if (!config_.keepTaskOutputs)
    for (const TaskRow& t : store_.tasks(job))
      if (t.output.rfind("tasks/", 0) == 0) removeOutput(outputPath(t));
  fs::remove(fs::path(jobFolder(job)) / kAliveFile, ec);
  store_.finishJobIfComplete(job, now);
  changed_.insert(job);
  ended_.insert(job);
  spdlog::info("job {} done: {} ({} files)", job, result.string(), files.size());
}

bool Dispatcher::assemblyFollows(const JobRow& job) const {
  return job.kind == "video" && config_.videoAssembly == "encode" && config_.assemblyOverlap;
}

void Dispatcher::launchNext(double now) {
  // A video's final encode starts with its first segment: it holds no rank (it runs here), so the chunks go on.
  if (config_.videoAssembly == "encode" && config_.assemblyOverlap)
    while (const std::optional<TaskRow> a = store_.nextFollowingAssembly()) launch(*a, now);
  const int cap = capacity(now);
  for (;;) {
    const int used = config_.ranks - freeRanks();
    const int free = hosts_.empty() ? cap - used : std::min(cap - used, hosts_.freeSlots(now));
    if (free <= 0) return;
    const std::optional<TaskRow> next = store_.nextRunnable(free, cap);
    if (!next) return;
    launch(*next, now);
  }
}

void Dispatcher::launch(const TaskRow& queued, double now) {
  const std::string token = wire::randomHex();
  Live l;
  l.attempt = store_.startAttempt(queued.job, queued.index, token, now);
  l.task = *store_.task(queued.job, queued.index);
  l.reports = queued.kind == TaskKind::Render;
  // On the nodes that are up: fewer ranks than the task's where they hold fewer. An assembly
  // runs on this machine and holds none of the render ranks.
  l.ranks = l.reports ? std::min(l.task.ranks, capacity(now)) : 0;
  l.deadline = now + config_.startTimeout;
  const TaskRow& t = l.task;
  changed_.insert(t.job);
  const std::string jobDir = jobFolder(t.job), out = outputPath(t), log = logPath(t);
  try {
    writeJobFile(t.job);
    fs::create_directories(fs::path(out).parent_path());
    fs::create_directories(fs::path(log).parent_path());
    removeOutput(out);
    std::ofstream(log, std::ios::app) << "=== task " << t.id() << " attempt " << l.attempt << " ===" << std::endl;
    const std::string jobFile = (fs::path(jobDir) / "job.xml").string();
    const std::optional<JobRow> job = store_.job(t.job);
    LaunchSpec spec;
    spec.name = "volfarm-" + std::to_string(t.job) + "-" + std::to_string(t.index);
    spec.logPath = log;
    spec.workDir = jobDir;
    if (t.kind == TaskKind::Render) {
      spec.mpi = true;
      spec.ranks = l.ranks;
      if (!hosts_.empty()) {
        const auto slots = hosts_.take(t.id(), l.ranks, now);
        if (!slots) throw std::runtime_error("no free slots on --hosts for " + std::to_string(l.ranks) + " ranks");
        spec.hosts = l.slots = hostsText(*slots);
        for (const auto& [node, n] : *slots) l.nodes.push_back(node);
      } else {
        spec.excludeNodes = hosts_.lostNodes(now);
      }
      spec.threadsPerRank = config_.threadsPerRank;
      spec.argv = {config_.farmRender, jobFile, "-o", out, "--data-root", config_.dataRoot, "--log-level", "info"};
      if (t.first >= 0 && job->kind == "video")
        spec.argv.insert(spec.argv.end(), {"--frames", rangeText(t), "--segment", segmentCodecOf(*job, t, config_, jobDir)});
      if (t.first >= 0 && job->kind == "samples") spec.argv.insert(spec.argv.end(), {"--timesteps", rangeText(t)});
      if (isEstimate(*job)) estimateArguments(*job, spec.argv);
      spec.argv.insert(spec.argv.end(), {"--report", workerEndpoint_, "--report-task", t.id(), "--report-attempt",
                                         std::to_string(l.attempt), "--report-interval",
                                         std::to_string(config_.heartbeatSeconds)});
      if (!serverPublicKey_.empty()) spec.argv.insert(spec.argv.end(), {"--report-server-key", serverPublicKey_});
      if (!config_.previews) spec.argv.push_back("--no-preview");
      spec.env = {{"VOLFARM_REPORT_TOKEN", token}};
    } else {
      spec.mpi = false;
      std::vector<std::string> parts;
      for (const TaskRow& r : store_.tasks(t.job))
        if (r.kind == TaskKind::Render) parts.push_back(outputPath(r));
      if (job->kind == "video")
        spec.argv = {config_.farmAssemble, "video", jobFile, "-o", out, "--mode", config_.videoAssembly};
      else
        spec.argv = {config_.farmAssemble, "samples", "-o", out};
      if (assemblyFollows(*job)) {
        const std::string alive = (fs::path(jobDir) / kAliveFile).string();
        touch(alive);
        spec.argv.insert(spec.argv.end(), {"--follow", std::to_string(int(kFollowSeconds)), "--follow-while", alive});
      }
      spec.argv.insert(spec.argv.end(), parts.begin(), parts.end());
    }
    Launcher& launcher = t.kind == TaskKind::Render ? render_ : local_;
    // The slots it holds go into its launch id: a restarted scheduler holds them again.
    l.launchId = launcher.launch(spec) + (spec.hosts.empty() ? "" : "@" + spec.hosts);
    store_.setLaunchId(t.job, t.index, l.launchId);
    std::string where = spec.hosts.empty() ? "" : " on " + spec.hosts;
    if (!spec.excludeNodes.empty()) {
      where += " (not on";
      for (const std::string& n : spec.excludeNodes) where += " " + n;
      where += ": lost)";
    }
    if (spec.mpi && l.ranks < t.ranks)
      where += " (" + std::to_string(l.ranks) + " of its " + std::to_string(t.ranks) + " ranks: nodes were lost)";
    spdlog::info("task {} ({} {}) attempt {}: launched {} on {} rank(s){}", t.id(), toString(t.kind), rangeText(t),
                 l.attempt, l.launchId, spec.mpi ? spec.ranks : 1, where);
    live_[t.id()] = l;
  } catch (const std::exception& e) {
    hosts_.give(t.id());
    spdlog::error("task {}: cannot launch: {}", t.id(), e.what());
    taskFailed(l, std::string("cannot launch: ") + e.what(), true, now);
  }
}

std::string Dispatcher::handleWorker(const void* data, size_t size, double now) {
  pb::WorkerMessage m;
  if (const auto refusal = wire::decode(data, size, size_t(config_.maxMessageBytes), m)) {
    pb::SchedulerMessage a = answer(0);
    a.mutable_error()->set_code(refusal->code);
    a.mutable_error()->set_message(refusal->message);
    return wire::encode(a);
  }
  pb::SchedulerMessage a = answer(m.seq());
  const auto it = live_.find(m.task_id());
  if (it == live_.end() || it->second.attempt != m.attempt() || it->second.task.token != m.token() ||
      !it->second.stopReason.empty()) {
    a.mutable_stop()->set_reason("task " + m.task_id() + " attempt " + std::to_string(m.attempt()) +
                                 " is not running here (cancelled, finished, timed out or replaced)");
    return wire::encode(a);
  }
  Live& l = it->second;
  l.attached = true;
  l.deadline = now + config_.heartbeatTimeout;
  switch (m.body_case()) {
    case pb::WorkerMessage::kHello: {
      std::string nodes;
      for (const std::string& n : m.hello().nodes()) nodes += (nodes.empty() ? "" : ",") + n;
      spdlog::info("task {} attempt {}: farm-render pid {} on {} reports ({} ranks on {})", m.task_id(), m.attempt(),
                   m.hello().pid(), m.hello().host(), m.hello().ranks(), nodes.empty() ? m.hello().host() : nodes);
      if (l.nodes.empty())
        for (const std::string& n : m.hello().nodes()) l.nodes.push_back(n);
      pb::Assignment& as = *a.mutable_assignment();
      as.set_task_id(m.task_id());
      as.set_attempt(m.attempt());
      as.set_range(rangeText(l.task));
      as.set_output(outputPath(l.task));
      as.set_heartbeat_seconds(config_.heartbeatSeconds);
      break;
    }
    case pb::WorkerMessage::kProgress: {
      const pb::TaskProgress& p = m.progress();
      l.done = std::clamp(p.done(), 0, l.task.total);
      changed_.insert(l.task.job);
      if (p.has_preview()) {
        pb::FramePreview preview = p.preview();
        preview.set_task_id(m.task_id());
        if (!previews_.put(l.task.job, preview))
          spdlog::warn("task {}: a live preview that is not a PNG of at most 320 pixels wide ({} bytes) was dropped",
                       m.task_id(), p.preview().png().size());
      }
      if (now - l.lastProgressWrite >= kProgressWriteEvery) {
        store_.recordProgress(l.task.job, l.task.index, l.done, 0);
        l.lastProgressWrite = now;
      }
      a.mutable_ack();
      break;
    }
    case pb::WorkerMessage::kResult:
      if (!m.result().accuracy().empty())
        TaskAccuracy(store_.database()).set(l.task.job, l.task.index, m.result().accuracy().substr(0, 1000));
      l.resultReceived = true;
      l.done = l.task.total;
      changed_.insert(l.task.job);
      a.mutable_ack();
      break;
    case pb::WorkerMessage::kFailure:
      l.failure = m.failure().message().substr(0, 2000);
      a.mutable_ack();
      break;
    case pb::WorkerMessage::kHeartbeat:
      a.mutable_ack();
      break;
    default:
      a.mutable_error()->set_code(pb::Error::BAD_MESSAGE);
      a.mutable_error()->set_message("worker message without a body");
  }
  return wire::encode(a);
}

bool Dispatcher::cancelJob(int64_t job, double now) {
  const std::optional<JobRow> row = store_.job(job);
  if (!row || isFinal(row->state)) return false;
  store_.cancel(job, now);
  for (auto& [id, l] : live_)
    if (l.task.job == job && l.stopReason.empty()) stopLive(l, "cancelled", now);
  cancelledJobs_.insert(job);
  changed_.insert(job);
  ended_.insert(job);
  removeCancelledFolders();
  spdlog::info("job {} cancelled", job);
  return true;
}

void Dispatcher::removeCancelledFolders() {
  for (auto it = cancelledJobs_.begin(); it != cancelledJobs_.end();) {
    bool running = false;
    for (const auto& [id, l] : live_) running = running || l.task.job == *it;
    if (running) {
      ++it;
      continue;
    }
    std::error_code ec;
    fs::remove_all(jobFolder(*it), ec);
    it = cancelledJobs_.erase(it);
  }
}

}  // namespace scheduler
