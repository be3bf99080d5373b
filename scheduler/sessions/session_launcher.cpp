#include "scheduler/sessions/session_launcher.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <zmq.hpp>

#include "farm/core/fnv1a.h"
#include "farm/job/dataset_identity.h"
#include "farm/job/job_parser.h"
#include "proto/curve_keys.h"
#include "proto/file_digest.h"
#include "proto/wake_fd.h"
#include "proto/wire.h"
#include "scheduler/sessions/session_budget.h"
#include "scheduler/zap_authenticator.h"

namespace scheduler {

namespace fs = std::filesystem;
namespace pb = volfarm::wire;

namespace {

constexpr char kPrefix[] = "session:";

double wallNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The value after `flag` in a command line, "" when absent.
std::string argOf(const std::vector<std::string>& argv, const std::string& flag) {
  for (size_t i = 0; i + 1 < argv.size(); ++i)
    if (argv[i] == flag) return argv[i + 1];
  return "";
}

bool isSessionId(const std::string& id) { return id.rfind(kPrefix, 0) == 0; }

// A task's launch id names its session's launch, so that what ran it (its
// nodes, its lost nodes) is known from the id alone, also after the task and
// its session ended and across a restart (the dispatcher keeps the id):
// "session:SESSION:N:LAUNCH" (N counts the tasks a launcher gave; LAUNCH is
// the inner launcher's id: "local:PID:START", "slurm:JOBID").
std::string taskIdOf(int64_t session, uint64_t n, const std::string& launch) {
  return std::string(kPrefix) + std::to_string(session) + ":" + std::to_string(n) + ":" + launch;
}
// A task's id as given, without the slots the dispatcher adds to the ids of
// tasks on a host list ("...@node1:2,node2:2", so a restart holds them again).
std::string withoutSlots(const std::string& id) { return id.substr(0, id.find('@')); }
// The parts of a task's id: its number and its session's launch ("" in an
// older scheduler's id, "session:SESSION:N").
size_t numberAt(const std::string& taskId) { return taskId.find(':', sizeof kPrefix - 1) + 1; }
uint64_t taskNumberOf(const std::string& taskId) { return std::strtoull(taskId.c_str() + numberAt(taskId), nullptr, 10); }
std::string sessionLaunchOfTaskId(const std::string& id) {
  const std::string taskId = withoutSlots(id);
  const size_t colon = taskId.find(':', numberAt(taskId));
  return colon == std::string::npos ? "" : taskId.substr(colon + 1);
}

// 8 hex digits of a text, stable across runs and builds.
std::string shortHash(const std::string& text) {
  char hex[9];
  std::snprintf(hex, sizeof hex, "%08x", farm::fnv1a32(text));
  return hex;
}

}  // namespace

SessionKey sessionKeyOf(const LaunchSpec& spec, std::string* why) {
  if (spec.argv.size() < 2) return {};
  try {
    farm::ParseOptions o;
    o.dataRoot = argOf(spec.argv, "--data-root");
    const farm::JobSpec job = farm::parseJobFile(spec.argv[1], o);
    return {farm::datasetKey(job.dataset), "ranks=" + std::to_string(spec.ranks) + "|hosts=" + spec.hosts +
                                               "|threads=" + std::to_string(spec.threadsPerRank)};
  } catch (const std::exception& e) {
    if (why) *why = e.what();
    return {};
  }
}

struct SessionLauncher::State {
  struct Session {
    int64_t id = 0;
    std::string token, shape, launchId, hosts, routing;
    std::set<std::string> datasets;  // of the tasks it ran (its ranks hold their steps)
    int ranks = 0, tasksDone = 0;
    uint64_t heldBytes = 0, nodePeakBytes = 0;
    uint64_t startPeakBytes = 0;  // its figure before its first task (what a new session costs)
    std::map<std::string, int> nodes;  // its ranks on each node (under Slurm: once it runs)
    // Under Slurm until it runs: the nodes it may land on, each with the most ranks it may get there.
    std::map<std::string, int> mayLandOn;
    std::string state = "starting";  // starting, idle, busy, ending, dead
    double idleSince = 0, lastSent = 0, endSent = 0, lastHeard = 0, endingSince = 0, startedAt = 0;
    bool queued = false;  // its launch waits in Slurm's queue
    std::optional<pb::SessionTask> pending;  // given, not yet taken
    std::string current;                     // the task's launch id while busy
    bool killed = false;
    int peakTold = -1;        // the tasks done when its peak was last logged
    bool startLearnt = false;  // the budget has what a rank cost at its start
  };
  struct Task {
    int64_t session = 0;
    std::string name;  // JOB/INDEX#ATTEMPT
    LaunchPoll poll{LaunchStatus::Running, -1, ""};
  };

  SessionLauncherOptions options;
  bool launcherPlaces = false;  // the inner launcher chooses the nodes (Slurm)
  std::string namePrefix;       // of every session's launch name
  double lastInnerPoll = -1e9, lastOthersPoll = -1e9;  // the caller's thread only
  zmq::context_t context{1};
  zmq::socket_t socket{context, zmq::socket_type::router};
  std::string endpoint;
  std::mutex mutex;  // everything below; the inner launcher is used on the caller's thread only
  std::map<int64_t, Session> sessions;
  std::map<std::string, Task> tasks;  // by launch id
  uint64_t nextTask = 1;
  int started = 0, evicted = 0, reused = 0;
  std::optional<SessionBudget> budget;  // with options.memoryPerNode
  std::atomic<bool> stopping{false};
  std::thread thread;
  wire::WakeFd wake;  // a task's end, for the scheduler's loop
  // The session thread's own: a task to send or a session to end (it sleeps
  // until a message, this, or its next due resend or idle end; no polling).
  wire::WakeFd kick;

  void sendTo(const Session& s, const pb::SessionControl& c) {
    if (s.routing.empty()) return;
    const std::string bytes = wire::encode(c);
    try {
      if (socket.send(zmq::buffer(s.routing), zmq::send_flags::sndmore | zmq::send_flags::dontwait))
        (void)socket.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
    } catch (const zmq::error_t&) {  // the peer is gone: its process ending tells the rest
    }
  }
  static pb::SessionControl control(uint64_t seq) {
    pb::SessionControl c;
    c.set_protocol_version(wire::kProtocolVersion);
    c.set_seq(seq);
    return c;
  }

  void handle(const std::string& routing, const zmq::message_t& body, double now) {
    pb::SessionMessage m;
    if (wire::decode(body.data(), body.size(), 1 << 20, m)) return;  // not ours: no answer
    const auto it = sessions.find(m.session_id());
    if (it == sessions.end() || it->second.token != m.token()) return;  // unknown or forged
    Session& s = it->second;
    s.routing = routing;
    s.lastHeard = now;
    pb::SessionControl answer = control(m.seq());
    if (m.has_beat()) {
      s.heldBytes = m.beat().held_bytes();
      s.tasksDone = m.beat().tasks_done();
      s.nodePeakBytes = std::max(s.nodePeakBytes, m.beat().node_peak_bytes());
      if (m.beat().node_peak_bytes() > 0 && s.peakTold != s.tasksDone) {
        s.peakTold = s.tasksDone;
        spdlog::info("session {}: its ranks use {} MiB on a node at their peak, {} ({} ranks, {} tasks)", s.id,
                     m.beat().node_peak_bytes() >> 20, s.tasksDone == 0 ? "at its start" : "in its last task", s.ranks,
                     s.tasksDone);
      }
      if (s.tasksDone == 0) {
        s.startPeakBytes = std::max(s.startPeakBytes, m.beat().node_peak_bytes());
        learnStart(s);
      } else if (budget && !s.nodes.empty())  // under Slurm only once placed: its ranks per node divide the figure
        budget->learn(budgetKeyOf(s.shape, s.datasets), mostRanksOnANode(s), s.tasksDone, m.beat().node_peak_bytes());
      if (s.pending && m.beat().running_task() == s.pending->task()) {
        s.pending.reset();  // taken
        s.state = "busy";
      } else if (!s.pending && !s.current.empty() && m.beat().running_task().empty()) {
        // Its task ended while no scheduler listened (a restart): the output decides.
        const auto t = tasks.find(s.current);
        if (t != tasks.end() && t->second.poll.status == LaunchStatus::Running) {
          t->second.poll = {LaunchStatus::Gone, -1, "it ended while the scheduler was away"};
          wake.signal();
        }
        s.current.clear();
        s.state = "idle";
        s.idleSince = now;
      } else if (s.state == "starting") {
        s.state = s.pending ? "busy" : "idle";
        s.idleSince = now;
      }
    } else if (m.has_task_end()) {
      const auto t = tasks.find(s.current);
      if (t != tasks.end() && t->second.name == m.task_end().task() && t->second.poll.status == LaunchStatus::Running) {
        t->second.poll = {LaunchStatus::Exited, m.task_end().exit_code(), ""};
        wake.signal();
        if (s.pending && s.pending->task() == m.task_end().task()) s.pending.reset();  // it ended, so it was taken
        s.current.clear();
        if (s.state == "busy") s.state = "idle";
        s.idleSince = now;
        writeRecord(s);
      }
    }
    if (s.state == "ending")
      answer.mutable_end()->set_reason(s.pending ? "replaced" : "idle for " + std::to_string(int(options.idleSeconds)) + " s");
    else
      answer.mutable_ack();
    sendTo(s, answer);
  }

  // Seconds until the session thread has something due: a resend of a task
  // not taken yet or of an end, an idle session's end; at most kIdleTurn.
  double nextDue(double now) const {
    constexpr double kIdleTurn = 0.25;  // how late an idle or held session's end may come
    double due = kIdleTurn;
    for (const auto& [id, s] : sessions) {
      if (s.pending && !s.routing.empty()) due = std::min(due, s.lastSent + kResendSeconds - now);
      if (s.state == "ending") due = std::min(due, s.endSent + kEndResendSeconds - now);
      if (s.state == "idle" && !s.pending) due = std::min(due, s.idleSince + options.idleSeconds - now);
    }
    return std::max(0.001, due);
  }
  static constexpr double kResendSeconds = 0.25, kEndResendSeconds = 0.5;

  void run() {
    double due = 0;
    while (!stopping) {
      zmq::pollitem_t items[] = {{socket.handle(), 0, ZMQ_POLLIN, 0}, {nullptr, kick.fd(), ZMQ_POLLIN, 0}};
      // Without an eventfd, every 5 ms as before.
      const int ms = kick.fd() < 0 ? 5 : int(std::ceil(due * 1000));
      zmq::poll(items, kick.fd() < 0 ? 1 : 2, std::chrono::milliseconds(ms));
      if (kick.fd() >= 0 && (items[1].revents & ZMQ_POLLIN)) kick.drain();
      std::lock_guard<std::mutex> lock(mutex);
      const double now = wallNow();
      for (int n = 0; n < 100; ++n) {
        zmq::message_t routing, body;
        if (!socket.recv(routing, zmq::recv_flags::dontwait)) break;
        if (!socket.get(zmq::sockopt::rcvmore)) continue;
        (void)socket.recv(body, zmq::recv_flags::dontwait);
        while (socket.get(zmq::sockopt::rcvmore)) (void)socket.recv(body, zmq::recv_flags::dontwait);
        handle(routing.to_string(), body, now);
      }
      for (auto& [id, s] : sessions) {
        if (s.pending && !s.routing.empty() && now - s.lastSent >= kResendSeconds) {  // until a beat says it was taken
          pb::SessionControl c = control(0);
          *c.mutable_task() = *s.pending;
          sendTo(s, c);
          s.lastSent = now;
        }
        if (s.state == "idle" && !s.pending && now - s.idleSince > options.idleSeconds) {
          spdlog::info("session {} ({} ranks, {} tasks): idle for {:.0f} s: ending it", id, s.ranks, s.tasksDone,
                       now - s.idleSince);
          s.state = "ending";
        } else if (s.state == "idle" && !s.pending && heldTooLong(s, now)) {
          spdlog::info("session {} ({} ranks, {} tasks): held its nodes for {:.0f} s, the most --session-max-hold "
                       "allows: ending it",
                       id, s.ranks, s.tasksDone, now - s.startedAt);
          s.state = "ending";
        }
        if (s.state == "ending" && s.endingSince == 0) s.endingSince = now;
        if (s.state == "ending" && now - s.endSent >= kEndResendSeconds) {
          pb::SessionControl c = control(0);
          c.mutable_end()->set_reason("ended by the scheduler");
          sendTo(s, c);
          s.endSent = now;
        }
      }
      due = nextDue(wallNow());
    }
  }

  // What a rank costs at a session's start, for the budget's charge of new
  // sessions: its figure at its start over its ranks on that node, so only
  // once those are known (under Slurm once it is placed: housekeeping calls
  // this then, as the session's first beat, even its first task's end, may
  // come before Slurm's record).
  void learnStart(Session& s) {
    if (!budget || s.startLearnt || s.nodes.empty() || s.startPeakBytes == 0) return;
    s.startLearnt = true;
    const int ranks = mostRanksOnANode(s);
    budget->learn(budgetKeyOf(s.shape, s.datasets), ranks, 0, s.startPeakBytes);
    spdlog::info("session {}: a rank costs {} MiB at a session's start ({} MiB on a node of {} of its ranks)", s.id,
                 (s.startPeakBytes / uint64_t(ranks)) >> 20, s.startPeakBytes >> 20, ranks);
  }

  // What the budget learns a session's use under: its shape and every dataset
  // it holds, so a session that took other data (rule 3) is charged as new
  // (its full hold) until it has said what it uses.
  static std::string budgetKeyOf(const std::string& shape, const std::set<std::string>& datasets) {
    std::string key = shape;
    for (const std::string& d : datasets) key += "|" + d;
    return key;
  }
  static int mostRanksOnANode(const Session& s) {
    int most = 1;
    for (const auto& [node, n] : s.nodes) most = std::max(most, n);
    return most;
  }
  // What the sessions on `node` are charged; those told to end count until they have (`ending`).
  // A session Slurm has not placed yet counts on every node it may land on.
  uint64_t usedOn(const std::string& node, bool ending) const {
    uint64_t used = 0;
    for (const auto& [id, s] : sessions) {
      const std::map<std::string, int>& where = s.nodes.empty() ? s.mayLandOn : s.nodes;
      const auto n = where.find(node);
      if (n != where.end() && (ending || s.state != "ending"))
        used += budget->charge(budgetKeyOf(s.shape, s.datasets), n->second, s.nodePeakBytes);
    }
    return used;
  }
  bool heldTooLong(const Session& s, double now) const {
    return options.maxHoldSeconds > 0 && now - s.startedAt >= options.maxHoldSeconds;
  }
  bool takesTask(const Session& s) const {
    return s.state == "idle" && !s.pending && s.current.empty() && !heldTooLong(s, wallNow());
  }
  int liveSessions() const {
    int n = 0;
    for (const auto& [id, s] : sessions) n += s.state != "dead" && s.state != "ending";
    return n;
  }
  // The nodes a new session of `ranks` on `hosts` will have: none yet where
  // the inner launcher places it (Slurm says once it runs).
  std::map<std::string, int> nodesOfNew(const std::string& hosts, int ranks) const {
    return launcherPlaces ? std::map<std::string, int>{} : ranksOnNodes(hosts, ranks);
  }
  // The least recently used session that takes a task and is `where`, or null.
  template <class Where>
  Session* leastRecentlyIdle(Where&& where) {
    Session* lru = nullptr;
    for (auto& [id, s] : sessions)
      if (takesTask(s) && where(s) && (!lru || s.idleSince < lru->idleSince)) lru = &s;
    return lru;
  }
  // Rule 1: an idle session of `shape` that holds `dataset`; rule 3 (`dataset`
  // ""): the least recently used idle one of `shape`. Null when none.
  Session* idleOf(const std::string& shape, const std::string& dataset) {
    return leastRecentlyIdle(
        [&](const Session& s) { return s.shape == shape && (dataset.empty() || s.datasets.count(dataset) > 0); });
  }
  int heldRanks() const {
    int held = 0;
    for (const auto& [id, s] : sessions)
      if (s.state != "dead" && s.state != "ending") held += s.ranks;
    return held;
  }
  // Rule 2: a new session of `ranks` on `nodes` fits beside the others (those
  // told to end count until they have), so starting it ends none.
  bool fitsBeside(int ranks, const std::map<std::string, int>& nodes, const std::string& budgetKey) const {
    if (options.maxRanks > 0 && heldRanks() + ranks > options.maxRanks) return false;
    if (options.maxSessions > 0 && liveSessions() >= options.maxSessions) return false;
    if (!budget) return true;
    std::vector<std::string> full;
    return roomFor(nodes, ranks, budgetKey, true, full);
  }
  // Room in the budget for a new session of `ranks` and `budgetKey` on `nodes`
  // (counting the sessions told to end: `ending`); `full` gets the nodes
  // without. Where the scheduler places the ranks, every node of the session
  // needs room; where Slurm does, enough of the nodes it may land on to hold them.
  bool roomFor(const std::map<std::string, int>& nodes, int ranks, const std::string& budgetKey, bool ending,
               std::vector<std::string>& full) const {
    int room = 0;
    for (const auto& [node, n] : nodes)
      if (usedOn(node, ending) + budget->charge(budgetKey, n, 0) <= budget->perNode())
        room += n;
      else
        full.push_back(node);
    return launcherPlaces ? room >= ranks : full.empty();
  }
  // Under Slurm: the nodes a new session may land on (`cpus` of each, sinfo),
  // with the most of its `ranks` it may get there.
  static std::map<std::string, int> landingNodes(const std::map<std::string, int>& cpus, int ranks, int threadsPerRank) {
    std::map<std::string, int> out;
    for (const auto& [node, c] : cpus)
      if (const int n = std::min(ranks, c / std::max(1, threadsPerRank)); n > 0) out[node] = n;
    return out;
  }
  // Rule 3 under a budget: `s` holding `dataset` too still fits its nodes.
  bool fitsWith(const Session& s, const std::string& dataset) const {
    if (!budget) return true;
    std::set<std::string> more = s.datasets;
    more.insert(dataset);
    const std::string now = budgetKeyOf(s.shape, s.datasets), then = budgetKeyOf(s.shape, more);
    for (const auto& [node, n] : s.nodes)
      if (usedOn(node, true) - budget->charge(now, n, s.nodePeakBytes) + budget->charge(then, n, s.nodePeakBytes) >
          budget->perNode())
        return false;
    return true;
  }
  // The least recently used idle session on one of `nodes`, or null.
  Session* idleOn(const std::map<std::string, int>& nodes) {
    return leastRecentlyIdle([&](const Session& s) {
      return std::any_of(nodes.begin(), nodes.end(), [&](const auto& n) { return s.nodes.count(n.first) > 0; });
    });
  }
  void evict(Session& s, const std::string& why) {
    spdlog::info("session {} ({} ranks, {} tasks, {} MiB held on rank 0, {} MiB at its peak on a node): evicted {}",
                 s.id, s.ranks, s.tasksDone, s.heldBytes >> 20, s.nodePeakBytes >> 20, why);
    s.state = "ending";
    ++evicted;
    kick.signal();  // told to end now, not at the session thread's next turn
  }

  std::string recordPath(int64_t id) const { return options.stateDir + "/session-" + std::to_string(id) + ".launch"; }
  // What a successor needs to follow the session again: one field a line.
  void writeRecord(const Session& s) const {
    const std::string path = recordPath(s.id), tmp = path + ".tmp";
    const auto t = tasks.find(s.current);
    {
      std::ofstream out(tmp);
      out << s.launchId << "\n" << s.id << "\n" << s.token << "\n" << s.shape << "\n" << s.ranks << "\n" << s.hosts
          << "\n" << s.current << "\n" << (t == tasks.end() ? "" : t->second.name) << "\n";
      for (const std::string& d : s.datasets) out << d << "\t";
      out << "\n" << std::to_string(s.startedAt) << "\n";  // the steady clock: the same for a successor on this machine
    }
    fs::rename(tmp, path);
  }
};

SessionLauncher::SessionLauncher(Launcher& inner, SessionLauncherOptions options)
    : inner_(inner), state_(std::make_unique<State>()) {
  State& st = *state_;
  st.options = std::move(options);
  st.launcherPlaces = inner_.choosesNodes();
  fs::create_directories(st.options.stateDir);
  st.namePrefix = "volfarm-session-" + shortHash(fs::canonical(st.options.stateDir).string()) + "-";
  if (st.options.memoryPerNode > 0) st.budget.emplace(st.options.memoryPerNode, sizeBytes(st.options.holdPerRank));
  st.socket.set(zmq::sockopt::linger, 0);
  if (!st.options.serverSecretKey.empty())
    wire::makeCurveServer(st.socket, {st.options.serverPublicKey, st.options.serverSecretKey}, kWorkerDomain);
  // The endpoint of the last run, so that its sessions (they redial by themselves) reach this one.
  const std::string keptPath = st.options.stateDir + "/endpoint";
  std::string kept;
  if (std::ifstream in(keptPath); in) std::getline(in, kept);
  bool keptBound = false;
  if (!kept.empty() && st.options.listen.find(":*") != std::string::npos &&
      kept.rfind(st.options.listen.substr(0, st.options.listen.size() - 1), 0) == 0) {
    try {
      st.socket.bind(kept);
      keptBound = true;
    } catch (const zmq::error_t& e) {
      spdlog::warn("sessions: cannot bind the session endpoint {} of the last run ({}): its sessions are ended", kept,
                   e.what());
    }
  }
  if (!keptBound) st.socket.bind(st.options.listen);
  const std::string bound = st.socket.get(zmq::sockopt::last_endpoint);
  std::ofstream(keptPath) << bound << "\n";
  st.endpoint = st.options.advertise.empty() ? bound : st.options.advertise;
  if (st.endpoint.size() > 2 && st.endpoint.compare(st.endpoint.size() - 2, 2, ":*") == 0)  // the bound port
    st.endpoint = st.endpoint.substr(0, st.endpoint.size() - 1) + bound.substr(bound.rfind(':') + 1);

  // Sessions an earlier scheduler left running: followed again when they can
  // reach this one (same endpoint), else ended. None is left running unknown.
  std::set<std::string> recorded;
  for (const auto& e : fs::directory_iterator(st.options.stateDir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("session-", 0) != 0 || e.path().extension() != ".launch") continue;
    std::ifstream in(e.path());
    std::vector<std::string> f(10);
    for (std::string& line : f) std::getline(in, line);
    const std::string& launchId = f[0];
    if (!launchId.empty()) recorded.insert(launchId);
    bool alive = false;
    if (!launchId.empty() && inner_.owns(launchId)) {
      const LaunchPoll p = inner_.poll({launchId})[launchId];
      alive = p.status == LaunchStatus::Running || p.status == LaunchStatus::Pending;
    }
    if (alive && keptBound && !f[1].empty()) {
      State::Session s;
      s.id = std::stoll(f[1]);
      s.token = f[2], s.shape = f[3], s.ranks = std::atoi(f[4].c_str()), s.hosts = f[5], s.launchId = launchId;
      s.nodes = st.nodesOfNew(s.hosts, s.ranks);  // under Slurm: learnt from its record at the next poll
      for (size_t at = 0, tab; (tab = f[8].find('\t', at)) != std::string::npos; at = tab + 1)
        s.datasets.insert(f[8].substr(at, tab - at));
      s.current = f[6];
      s.state = s.current.empty() ? "idle" : "busy";
      s.idleSince = s.lastHeard = wallNow();
      s.startedAt = f[9].empty() ? wallNow() : std::atof(f[9].c_str());
      if (!s.current.empty()) st.tasks[s.current] = {s.id, f[7], {LaunchStatus::Running, -1, ""}};
      spdlog::info("session {} of an earlier scheduler found again ({}{})", s.id, s.state,
                   s.current.empty() ? "" : ", task " + f[7]);
      st.nextTask = std::max<uint64_t>(st.nextTask, (s.current.empty() ? 0 : taskNumberOf(s.current)) + 1);
      st.sessions[s.id] = std::move(s);
      continue;
    }
    if (alive) {
      spdlog::warn("ending session {} left running by an earlier scheduler ({})", name, launchId);
      inner_.kill(launchId);
    }
    fs::remove(e.path());
  }
  // Launches under our sessions' name that no record names (the scheduler died
  // between the launch and its record): nothing can follow them, so they end.
  try {
    for (const std::string& id : inner_.launchesNamed(st.namePrefix))
      if (!recorded.count(id)) {
        spdlog::warn("ending session launch {} ({}...) that no session record names", id, st.namePrefix);
        inner_.kill(id);
      }
  } catch (const std::exception& e) {
    spdlog::warn("sessions: cannot list the launches named {}...: {}", st.namePrefix, e.what());
  }
  st.thread = std::thread([s = state_.get()] {
    try {
      s->run();
    } catch (const std::exception& e) {
      spdlog::error("sessions: the session thread stopped: {}", e.what());
    }
  });
}

SessionLauncher::~SessionLauncher() {
  State& st = *state_;
  // Idle sessions end now; busy ones go on with their task, as cold launches
  // do over a restart: a successor follows them again (their records stay),
  // and without one they end after their task (--session-orphan).
  std::vector<std::string> idle;
  {
    std::lock_guard<std::mutex> lock(st.mutex);
    for (auto& [id, s] : st.sessions)
      if (s.current.empty()) s.state = "ending", idle.push_back(s.launchId);
  }
  st.kick.signal();
  const double until = wallNow() + 3;
  const auto pace = std::chrono::duration<double>(std::max(0.05, inner_.pollSeconds()));  // Slurm: squeue once a second
  while (!idle.empty() && wallNow() < until) {
    std::this_thread::sleep_for(pace);
    std::vector<std::string> still;
    for (auto& [id, p] : inner_.poll(idle))
      if (p.status == LaunchStatus::Running || p.status == LaunchStatus::Pending) still.push_back(id);
    idle = still;
  }
  for (const std::string& id : idle) inner_.kill(id);
  for (int n = 0; n < 40 && !idle.empty(); ++n) {  // reaped, so no rank outlives us
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::vector<std::string> still;
    for (auto& [id, p] : inner_.poll(idle))
      if (p.status == LaunchStatus::Running) still.push_back(id);
    idle = still;
  }
  st.stopping = true;
  st.kick.signal();
  st.thread.join();
  std::lock_guard<std::mutex> lock(st.mutex);
  for (auto& [id, s] : st.sessions)
    if (s.current.empty()) fs::remove(st.recordPath(id));
}

std::string SessionLauncher::endpoint() const { return state_->endpoint; }
std::string SessionLauncher::launchNamePrefix() const { return state_->namePrefix; }
int SessionLauncher::wakeFd() const { return state_->wake.fd(); }
void SessionLauncher::drainWake() { state_->wake.drain(); }

bool SessionLauncher::owns(const std::string& id) const { return isSessionId(id) || inner_.owns(id); }
// A session's task is polled here, at no cost, so its end dispatches the next
// task at once; what asks the inner launcher (Slurm's squeue) keeps to its pace.
double SessionLauncher::pollSeconds() const { return 0; }

std::string SessionLauncher::launch(const LaunchSpec& spec) {
  State& st = *state_;
  const bool render = spec.mpi && !spec.argv.empty() && spec.argv[0] == st.options.farmRender;
  std::string why;
  const SessionKey key = render ? sessionKeyOf(spec, &why) : SessionKey{};
  if (render && key.dataset.empty())
    spdlog::warn("task {}: runs as a launch of its own: its job cannot be read here ({})", argOf(spec.argv, "--report-task"), why);
  if (key.dataset.empty()) return inner_.launch(spec);  // not a render task, or a job it cannot read: cold

  pb::SessionTask task;
  task.set_task(argOf(spec.argv, "--report-task") + "#" + argOf(spec.argv, "--report-attempt"));
  task.mutable_args()->Add(spec.argv.begin() + 1, spec.argv.end());
  if (spec.threadsPerRank > 0) {
    task.add_args("--threads");
    task.add_args(std::to_string(spec.threadsPerRank));
  }
  for (const auto& [k, v] : spec.env)
    if (k == "VOLFARM_REPORT_TOKEN") task.set_report_token(v);
  task.set_log_path(spec.logPath);

  // Where the new session's ranks would be: --hosts', or under Slurm with a budget the nodes it may land
  // on (sinfo, asked here and not under the lock), so that the budget holds before the allocation is asked for.
  const std::map<std::string, int> newNodes =
      !st.launcherPlaces ? ranksOnNodes(spec.hosts, spec.ranks)
      : st.budget        ? State::landingNodes(inner_.nodeCpus(spec.excludeNodes), spec.ranks, spec.threadsPerRank)
                         : std::map<std::string, int>{};
  std::unique_lock<std::mutex> lock(st.mutex);
  const double now = wallNow();
  const std::string newKey = State::budgetKeyOf(key.shape, {key.dataset});
  // The placement rule (session_launcher.h): 1. an idle holder of the data;
  // 2. a new session that ends none; 3. an idle session of the shape, which
  // loads the data beside its own; 4. a new one in the room of evicted ones.
  State::Session* chosen = st.idleOf(key.shape, key.dataset);
  if (!chosen && !st.fitsBeside(spec.ranks, newNodes, newKey)) {
    chosen = st.idleOf(key.shape, "");
    if (chosen && !st.fitsWith(*chosen, key.dataset)) chosen = nullptr;
    if (chosen) {
      ++st.reused;
      spdlog::info("session {} ({} tasks, {} datasets held): takes a task of {} (another dataset) rather than be "
                   "ended for a new session",
                   chosen->id, chosen->tasksDone, chosen->datasets.size(), spec.argv[1]);
    }
  }
  if (!chosen) {
    // Room first: idle sessions end, least recently used first.
    int held = st.heldRanks();
    while (st.options.maxRanks > 0 && held + spec.ranks > st.options.maxRanks) {
      State::Session* lru = st.leastRecentlyIdle([](const State::Session&) { return true; });
      if (!lru) break;
      st.evict(*lru, "to free ranks for a session of " + spec.argv[1] + ": the sessions hold all " +
                         std::to_string(st.options.maxRanks) + " ranks");
      held -= lru->ranks;
    }
    while (st.options.maxSessions > 0 && st.liveSessions() >= st.options.maxSessions) {
      State::Session* lru = st.leastRecentlyIdle([](const State::Session&) { return true; });
      if (!lru) break;
      st.evict(*lru, "for a session of " + spec.argv[1] + ": --session-max " +
                         std::to_string(st.options.maxSessions) + " sessions are running");
    }
    if (st.options.maxSessions > 0 && st.liveSessions() >= st.options.maxSessions) {
      spdlog::info("task {}: all {} sessions --session-max allows are busy: it runs as a launch of its own",
                   argOf(spec.argv, "--report-task"), st.options.maxSessions);
      lock.unlock();
      return inner_.launch(spec);
    }
    std::vector<std::string> noRoom;  // under Slurm: nodes the allocation must not use
    if (st.budget && !makeRoom(lock, newKey, newNodes, spec.ranks, spec.argv[1], noRoom)) {
      lock.unlock();
      return inner_.launch(spec);  // no room for a session: the task runs, cold
    }
    State::Session s;
    s.id = std::stoll(wire::randomHex(6), nullptr, 16);  // 48 random bits: unique across schedulers side by side
    ++st.started;
    s.token = wire::randomHex();
    s.shape = key.shape;
    s.ranks = spec.ranks;
    s.hosts = spec.hosts;
    s.nodes = st.nodesOfNew(s.hosts, s.ranks);
    if (st.launcherPlaces)
      for (const auto& [node, n] : newNodes)
        if (std::find(noRoom.begin(), noRoom.end(), node) == noRoom.end()) s.mayLandOn[node] = n;
    s.lastHeard = s.startedAt = now;
    LaunchSpec ls;
    ls.name = st.namePrefix + std::to_string(s.id);
    ls.argv = {st.options.farmRender, "--serve", "--session-endpoint", st.endpoint, "--session-id",
               std::to_string(s.id), "--session-orphan", std::to_string(st.options.orphanSeconds),
               "--hold-per-rank", st.options.holdPerRank, "--log-level", "info"};
    if (!st.options.serverSecretKey.empty())
      ls.argv.insert(ls.argv.end(), {"--session-server-key", st.options.serverPublicKey});
    ls.ranks = spec.ranks;
    ls.hosts = spec.hosts;
    ls.excludeNodes = spec.excludeNodes;  // lost nodes (Slurm's --exclude), and those without room in the budget
    ls.excludeNodes.insert(ls.excludeNodes.end(), noRoom.begin(), noRoom.end());
    ls.threadsPerRank = spec.threadsPerRank;  // Slurm's --cpus-per-task; each task names its own --threads
    ls.timeLimitSeconds = st.options.allocationSeconds;
    ls.mpi = true;
    ls.env = {{"VOLFARM_SESSION_TOKEN", s.token}};
    ls.logPath = st.options.stateDir + "/session-" + std::to_string(s.id) + ".log";
    ls.workDir = spec.workDir;
    lock.unlock();
    s.launchId = inner_.launch(ls);  // throws when refused: the dispatcher fails the attempt
    lock.lock();
    std::string notOn;
    for (const std::string& n : noRoom) notOn += (notOn.empty() ? "" : " ") + n;
    spdlog::info("session {}: started for {} ({} ranks{}{}{})", s.id, spec.argv[1], s.ranks, s.hosts.empty() ? "" : " on ",
                 s.hosts, notOn.empty() ? "" : ", not on " + notOn + ": no room in the memory budget");
    chosen = &(st.sessions[s.id] = std::move(s));
  }
  const std::string id = taskIdOf(chosen->id, st.nextTask++, chosen->launchId);
  chosen->datasets.insert(key.dataset);
  chosen->pending = std::move(task);
  chosen->lastSent = 0;  // the thread sends it now (or when the session says hello)
  if (chosen->state == "idle") chosen->state = "busy";
  chosen->current = id;
  st.tasks[id] = {chosen->id, chosen->pending->task(), {LaunchStatus::Running, -1, ""}};
  st.writeRecord(*chosen);
  st.kick.signal();
  return id;
}

bool SessionLauncher::makeRoom(std::unique_lock<std::mutex>& lock, const std::string& budgetKey,
                               const std::map<std::string, int>& nodes, int ranks, const std::string& job,
                               std::vector<std::string>& exclude) {
  State& st = *state_;
  const double until = wallNow() + 10;  // for evicted sessions to end (the idle reaper kills them after 5 s)
  for (;;) {
    // The nodes without room: counting the sessions told to end, and once they have.
    std::vector<std::string> full, fullOnceEnded;
    if (st.roomFor(nodes, ranks, budgetKey, true, full)) {
      exclude = st.launcherPlaces ? full : std::vector<std::string>{};
      return true;
    }
    // Under Slurm no node to blame: its nodes hold fewer ranks than the session, or sinfo listed none;
    // the budget acts once Slurm has placed it.
    if (full.empty()) return exclude.clear(), true;
    const bool fitsOnceEnded = st.roomFor(nodes, ranks, budgetKey, false, fullOnceEnded);
    const std::string node = fullOnceEnded.empty() ? full.front() : fullOnceEnded.front();
    const uint64_t used = st.usedOn(node, !fitsOnceEnded), need = st.budget->charge(budgetKey, nodes.at(node), 0);
    const std::string why = "for a session of " + job + ": " + node + " would hold " +
                            std::to_string((used + need) >> 20) + " MiB of its budget of " +
                            std::to_string(st.budget->perNode() >> 20) + " MiB";
    if (!fitsOnceEnded) {
      std::map<std::string, int> without;
      for (const std::string& n : fullOnceEnded) without[n] = 1;
      if (State::Session* lru = st.idleOn(without)) {
        st.evict(*lru, why);
        continue;
      }
    }
    if (!fitsOnceEnded || wallNow() > until) {
      spdlog::warn("no room in the session memory budget {} (the sessions there are busy): the task runs as a launch "
                   "of its own", why);
      return false;
    }
    lock.unlock();  // the session thread tells them to end; housekeeping reaps them
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    housekeeping();
    lock.lock();
  }
}

void SessionLauncher::housekeeping() {
  State& st = *state_;
  std::vector<std::string> ids;
  {
    std::lock_guard<std::mutex> lock(st.mutex);
    for (auto& [id, s] : st.sessions)
      if (s.state != "dead") ids.push_back(s.launchId);
  }
  if (ids.empty()) return;
  std::vector<std::string> kill;
  {
    std::lock_guard<std::mutex> lock(st.mutex);
    const double now = wallNow();
    for (auto& [id, s] : st.sessions) {
      // Busy sessions are the dispatcher's to judge (the task's heartbeats); idle ones beat to us.
      if (s.state == "idle" && now - s.lastHeard > st.options.silentSeconds) {
        spdlog::warn("session {}: silent for {:.0f} s while idle: killing it", id, now - s.lastHeard);
        s.state = "ending";
        s.endingSince = now - 10;
      }
      if (s.state == "ending" && s.endingSince > 0 && now - s.endingSince > 5 && !s.killed) {
        kill.push_back(s.launchId);
        s.killed = true;
      }
    }
    // A session that grew (a later task used more) may push its nodes past the budget: idle ones make room.
    std::set<std::string> nodes;
    for (const auto& [id, s] : st.sessions)
      for (const auto& [node, n] : s.nodes) nodes.insert(node);
    for (const std::string& node : st.budget ? nodes : std::set<std::string>{})
      while (st.usedOn(node, false) > st.budget->perNode()) {
        State::Session* lru = st.idleOn({{node, 1}});
        if (!lru) break;
        st.evict(*lru, "as " + node + "'s sessions use " + std::to_string(st.usedOn(node, false) >> 20) +
                           " MiB of its budget of " + std::to_string(st.budget->perNode() >> 20) + " MiB");
      }
  }
  for (const std::string& id : kill) inner_.kill(id);
  // The inner launcher is asked no more often than it wants (Slurm: once a second).
  if (wallNow() - st.lastInnerPoll < inner_.pollSeconds()) return;
  st.lastInnerPoll = wallNow();
  const auto polls = inner_.poll(ids);
  // Where Slurm placed the sessions that have begun to run: the memory budget counts them there.
  std::map<std::string, std::map<std::string, int>> placed;  // their ranks on each node (Slurm's record)
  if (st.launcherPlaces) {
    std::vector<std::string> unplaced;
    {
      std::lock_guard<std::mutex> lock(st.mutex);
      for (const auto& [id, s] : st.sessions) {
        const auto p = polls.find(s.launchId);
        if (s.nodes.empty() && p != polls.end() && p->second.status == LaunchStatus::Running)
          unplaced.push_back(s.launchId);
      }
    }
    for (const std::string& id : unplaced) placed[id] = inner_.ranksPerNode(id);
  }
  std::lock_guard<std::mutex> lock(st.mutex);
  for (auto it = st.sessions.begin(); it != st.sessions.end();) {
    State::Session& s = it->second;
    const auto p = polls.find(s.launchId);
    if (p != polls.end()) s.queued = p->second.status == LaunchStatus::Pending;
    if (const auto n = placed.find(s.launchId); n != placed.end() && !n->second.empty() && s.nodes.empty()) {
      s.nodes = n->second;
      s.mayLandOn.clear();
      st.learnStart(s);  // its start may have been reported before Slurm's record said where it runs
      std::string list;
      for (const auto& [node, ranks] : n->second) list += (list.empty() ? "" : ",") + node + ":" + std::to_string(ranks);
      spdlog::info("session {}: runs on {} ({})", s.id, list, s.launchId);
    }
    if (s.state == "dead" || p == polls.end() ||
        (p->second.status != LaunchStatus::Exited && p->second.status != LaunchStatus::Gone)) {
      ++it;
      continue;
    }
    const int code = p->second.status == LaunchStatus::Exited ? p->second.exitCode : 128 + 9;
    const auto t = st.tasks.find(s.current);
    if (t != st.tasks.end() && t->second.poll.status == LaunchStatus::Running) {
      // The task ends with its session (killed, aborted, stopped): the dispatcher retries it.
      t->second.poll = {LaunchStatus::Exited, code == 0 ? 128 + 9 : code,
                        "its session " + std::to_string(s.id) + " ended (exit code " + std::to_string(code) + ")"};
      spdlog::warn("session {}: ended during task {} (exit code {})", s.id, t->second.name, code);
    } else if (s.state != "ending") {
      spdlog::warn("session {}: ended by itself (exit code {})", s.id, code);
    }
    fs::remove(st.recordPath(s.id));
    it = st.sessions.erase(it);
  }
}

std::map<std::string, LaunchPoll> SessionLauncher::poll(const std::vector<std::string>& ids) {
  housekeeping();
  std::map<std::string, LaunchPoll> out;
  std::vector<std::string> others;
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    for (const std::string& id : ids) {
      if (!isSessionId(id)) {
        others.push_back(id);
        continue;
      }
      const auto t = state_->tasks.find(withoutSlots(id));
      // Not ours: an earlier scheduler's session, ended at our start; the output decides.
      if (t == state_->tasks.end()) {
        out[id] = {LaunchStatus::Gone, -1, "a session of an earlier scheduler"};
        continue;
      }
      out[id] = t->second.poll;
      // A session whose launch waits in Slurm's queue: its task waits too (the start timeout counts from its run).
      if (const auto s = state_->sessions.find(t->second.session);
          t->second.poll.status == LaunchStatus::Running && s != state_->sessions.end() && s->second.queued)
        out[id] = {LaunchStatus::Pending, -1, "its session " + std::to_string(s->second.id) + " waits in the queue"};
      if (t->second.poll.status != LaunchStatus::Running) state_->tasks.erase(t);  // told once
    }
  }
  // Cold launches: asked no more often than the inner launcher wants; until then no word (the dispatcher waits).
  if (!others.empty() && wallNow() - state_->lastOthersPoll >= inner_.pollSeconds()) {
    state_->lastOthersPoll = wallNow();
    for (auto& [k, v] : inner_.poll(others)) out[k] = v;
  }
  return out;
}

std::string SessionLauncher::sessionLaunchOf(const std::string& taskId) const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  const auto t = state_->tasks.find(withoutSlots(taskId));
  if (t == state_->tasks.end() || t->second.poll.status != LaunchStatus::Running) return "";  // ended already
  const auto s = state_->sessions.find(t->second.session);
  return s == state_->sessions.end() ? "" : s->second.launchId;
}

// Both end the whole session: its ranks are in the middle of the task.
void SessionLauncher::stop(const std::string& id) {
  if (!isSessionId(id)) return inner_.stop(id);
  const std::string launchId = sessionLaunchOf(id);
  if (!launchId.empty()) inner_.stop(launchId);
}

void SessionLauncher::kill(const std::string& id) {
  if (!isSessionId(id)) return inner_.kill(id);
  const std::string launchId = sessionLaunchOf(id);
  if (!launchId.empty()) inner_.kill(launchId);
}

// A task's nodes and lost nodes are its session's (Slurm keeps an ended job's record a while).
std::vector<Launcher::LostNode> SessionLauncher::lostNodes(const std::string& id, const std::vector<std::string>& nodes,
                                                           const std::string& log) {
  const std::string launch = isSessionId(id) ? sessionLaunchOfTaskId(id) : id;
  return inner_.lostNodes(launch.empty() ? id : launch, nodes, log);
}

std::vector<std::string> SessionLauncher::nodesOf(const std::string& id) {
  if (!isSessionId(id)) return inner_.nodesOf(id);
  const std::string launch = sessionLaunchOfTaskId(id);
  return launch.empty() ? std::vector<std::string>{} : inner_.nodesOf(launch);
}

std::vector<SessionLauncher::SessionInfo> SessionLauncher::sessions() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  std::vector<SessionInfo> out;
  for (const auto& [id, s] : state_->sessions)
    out.push_back({id, s.shape, s.launchId, s.state, {s.datasets.begin(), s.datasets.end()}, s.ranks, s.tasksDone,
                   s.heldBytes, s.nodePeakBytes});
  return out;
}

int SessionLauncher::sessionsEvicted() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->evicted;
}

int SessionLauncher::sessionsReused() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->reused;
}

int SessionLauncher::sessionsStarted() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->started;
}

}  // namespace scheduler
