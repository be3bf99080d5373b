// The soak of the front door with warm sessions (issue 25), bounded in count
// and time: `clients` clients, each its own connection, submit `jobs` small
// jobs spread evenly over `seconds` (image jobs of two generated datasets, and
// every tenth a short video in two chunks), while a farm-render rank of a
// running session is killed with SIGKILL every `killEvery` seconds on average.
// Then it checks what a user and an operator count on:
//   - every job ended, done with the right output (the same pixels as a cold
//     farm-render run of the same job) or failed with a reason;
//   - no job lost (every submit has its job, and no job more), none run twice
//     (at most one attempt of a task is done, and a task's attempts never
//     overlap);
//   - the scheduler's resident memory and open files (/proc/PID/fd) stay flat:
//     the last fifth of the run holds no more than the first fifth, give or
//     take a margin;
//   - no session churn: the placement rule (docs/scheduler.md, "Which
//     session") starts the two sessions of the two slots and one for each
//     session a kill ended, and ends none for another dataset (the scheduler's
//     log counts starts, evictions and idle sessions that took other data);
// and it reports the submit-to-done latency (p50, p99). bench/bench_soak runs
// the long form, tests/scheduler/soak_test.cpp a short one under CTest.
#pragma once

#include <sqlite3.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "farm/image/image_io.h"
#include "proto/curve_keys.h"
#include "proto/file_digest.h"
#include "proto/wire.h"
#include "tests/scheduler/farm_harness.h"
#include "tests/scheduler/reference_run.h"

namespace farmtest {

struct SoakOptions {
  int clients = 8;
  int jobs = 500;
  double seconds = 300;    // over which the submits are spread
  double killEvery = 10;   // mean seconds between kills of a session's rank (0: none)
  double drainSeconds = 300;  // after the last submit, for the last jobs to end
  unsigned seed = 25;
};

struct SoakJob {
  int client = 0, variant = 0;
  std::string id;           // "" when the submit was not answered
  double submitted = 0, ended = -1;  // wall seconds since the soak's start
  std::string state, error;
};

struct SoakSample {
  double at = 0;
  uint64_t rss = 0;
  int fds = 0;
};

struct SoakReport {
  std::vector<SoakJob> jobs;
  std::vector<SoakSample> samples;  // the scheduler's, once a second
  int kills = 0, done = 0, failed = 0, attempts = 0, retried = 0;
  int sessionsStarted = 0, sessionsEvicted = 0, sessionsReused = 0;  // from the scheduler's log
  double wall = 0, p50 = 0, p99 = 0;
  std::vector<std::string> problems;  // empty: the soak held
  SoakJob slowest;                    // from submit to its end
};

namespace soak {

inline double wallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The job variants: small images of two datasets at odd sizes, and a short video.
inline bool isVideo(int variant) { return variant == 0; }
inline std::string variantXml(int variant) {
  if (isVideo(variant))
    return R"(<job kind="video" name="soak-video">
  <dataset source="gen:taylor-green" resolution="16" timesteps="2"/>
  <video width="48" height="32" fps="8" duration="1" bitrate="1M"/>
  <keyframe azimuth="10" zenith="60" time="0"><annotation>a</annotation></keyframe>
  <keyframe azimuth="100" zenith="70" time="1"/>
</job>
)";
  const char* source = variant % 2 ? "marschner-lobb" : "sphere-shells";
  const int w = 24 + 8 * variant, h = 16 + 5 * variant;
  return std::string(R"(<job kind="image" name="soak-)") + std::to_string(variant) + R"(">
  <dataset source="gen:)" + source + R"(" resolution="24"/>
  <image width=")" + std::to_string(w) + R"(" height=")" + std::to_string(h) + R"("/>
  <keyframe azimuth=")" + std::to_string(37 * variant % 360) + R"(" zenith=")" + std::to_string(30 + 11 * variant) + R"("/>
</job>
)";
}
inline std::string variantOutput(int variant) {
  return isVideo(variant) ? "soak-video.mkv" : "soak-" + std::to_string(variant) + ".png";
}
constexpr int kVariants = 6;
inline int variantOf(int job) { return job % 10 == 9 ? 0 : 1 + job % (kVariants - 1); }

// The pixels of an output: a PNG's, or every decoded frame of a video.
inline std::vector<uint8_t> pixelsOf(const fs::path& file) {
  if (file.extension() == ".png") return farm::readPng(file.string()).rgb;
  std::vector<uint8_t> all;
  for (const farm::ImageRGB8& f : decodedFrames(file)) all.insert(all.end(), f.rgb.begin(), f.rgb.end());
  return all;
}

// A cold farm-render run of each variant on one rank (the soak's tasks run on one).
inline std::map<int, std::vector<uint8_t>> references(const fs::path& dir) {
  std::map<int, std::vector<uint8_t>> out;
  for (int v = 0; v < kVariants; ++v) {
    const fs::path job = dir / ("reference-" + std::to_string(v) + ".xml"), result = dir / ("reference-" + variantOutput(v));
    writeFile(job, variantXml(v));
    const Outcome r = run({MPIEXEC, "-np", "1", program("worker/farm-render"), job.string(), "-o", result.string(),
                           "--threads", "1", "--log-level", "warn"});
    if (r.exitCode != 0) throw std::runtime_error("the reference run of variant " + std::to_string(v) + " failed: " + r.err);
    out[v] = pixelsOf(result);
  }
  return out;
}

inline int openFiles(pid_t pid) {
  int n = 0;
  std::error_code ec;
  for (fs::directory_iterator it("/proc/" + std::to_string(pid) + "/fd", ec), end; !ec && it != end; it.increment(ec)) ++n;
  return n;
}

// One client: its own CURVE connection; submits its jobs on time and watches
// each until it ends, all on one socket.
class Client {
 public:
  Client(const Farm& farm, const std::string& who) : socket_(context_, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::linger, 0);
    wire::makeCurveClient(socket_, wire::readPublicKey((farm.keys / "server.pub").string()),
                          wire::readKeyPair((farm.dir / who).string(), "client"));
    socket_.connect(farm.endpoint);
  }
  // Runs `mine` (indexes into jobs), submitting each at its time; returns when all ended or at `until`.
  void run(std::vector<SoakJob>& jobs, const std::vector<size_t>& mine, const std::vector<double>& at, double t0,
           double until, std::mutex& mutex) {
    size_t next = 0;
    std::map<uint64_t, size_t> submits, watches;  // request id -> job index
    int open = 0;
    while (wallSeconds() < until && (next < mine.size() || open > 0)) {
      if (next < mine.size() && wallSeconds() - t0 >= at[next]) {
        const size_t j = mine[next++];
        volfarm::wire::ClientRequest r;
        r.mutable_submit()->set_job_xml(variantXml(jobs[j].variant));
        r.mutable_submit()->set_file_name("soak.xml");
        r.mutable_submit()->set_client_request_id(wire::randomHex());
        {
          std::lock_guard<std::mutex> lock(mutex);
          jobs[j].submitted = wallSeconds() - t0;
        }
        submits[send(r)] = j;
        ++open;
      }
      zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
      const double wait = next < mine.size() ? std::max(0.0, t0 + at[next] - wallSeconds()) : 0.2;
      if (zmq::poll(&item, 1, std::chrono::milliseconds(int(std::min(wait, 0.2) * 1000))) <= 0) continue;
      zmq::message_t m;
      while (socket_.recv(m, zmq::recv_flags::dontwait)) {
        volfarm::wire::ServerReply reply;
        if (!reply.ParseFromArray(m.data(), int(m.size()))) continue;
        std::lock_guard<std::mutex> lock(mutex);
        if (const auto s = submits.find(reply.request_id()); s != submits.end()) {
          SoakJob& job = jobs[s->second];
          submits.erase(s);
          if (!reply.has_submitted()) {
            job.state = "refused", job.error = reply.error().message(), job.ended = wallSeconds() - t0;
            --open;
            continue;
          }
          job.id = reply.submitted().job_id();
          volfarm::wire::ClientRequest w;
          w.mutable_watch()->set_job_id(job.id);
          watches[send(w)] = &job - jobs.data();
        } else if (const auto w = watches.find(reply.request_id()); w != watches.end()) {
          SoakJob& job = jobs[w->second];
          if (!reply.has_progress()) {
            job.state = "watch refused", job.error = reply.error().message(), job.ended = wallSeconds() - t0;
            watches.erase(w);
            --open;
          } else if (reply.progress().final()) {
            job.state = wire::stateName(reply.progress().job().state());
            job.error = reply.progress().job().error();
            job.ended = wallSeconds() - t0;
            watches.erase(w);
            --open;
          }
        }
      }
    }
  }

 private:
  uint64_t send(volfarm::wire::ClientRequest r) {
    r.set_protocol_version(wire::kProtocolVersion);
    r.set_request_id(++id_);
    const std::string b = wire::encode(r);
    socket_.send(zmq::buffer(b), zmq::send_flags::none);
    return id_;
  }
  zmq::context_t context_{1};
  zmq::socket_t socket_;
  uint64_t id_ = 0;
};

// The sessions' placement, from the scheduler's log (scheduler/sessions/session_launcher.cpp's lines).
inline void checkSessions(const std::string& log, int slots, SoakReport& report) {
  report.sessionsStarted = int(countOf(log, ": started for "));
  report.sessionsEvicted = int(countOf(log, "): evicted "));
  report.sessionsReused = int(countOf(log, "rather than be ended for a new session"));
  if (report.sessionsStarted > slots + report.kills)
    report.problems.push_back("session churn: " + std::to_string(report.sessionsStarted) + " sessions started for " +
                              std::to_string(slots) + " slots and " + std::to_string(report.kills) + " kills (" +
                              std::to_string(report.sessionsEvicted) + " evicted)");
}

inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(std::ceil(p * double(v.size())) - 1))];
}

// The attempts of every task: at most one done, none overlapping the next.
inline void checkAttempts(const fs::path& db, SoakReport& report) {
  sqlite3* h = nullptr;
  sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_busy_timeout(h, 5000);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h, "SELECT job_id, idx, attempt, started_at, ended_at, outcome FROM attempts ORDER BY job_id, idx, attempt",
                     -1, &s, nullptr);
  std::map<std::pair<int, int>, int> doneCount;
  std::pair<int, int> last{-1, -1};
  double lastEnd = 0;
  while (sqlite3_step(s) == SQLITE_ROW) {
    const std::pair<int, int> task{sqlite3_column_int(s, 0), sqlite3_column_int(s, 1)};
    const int attempt = sqlite3_column_int(s, 2);
    const double start = sqlite3_column_double(s, 3), end = sqlite3_column_double(s, 4);
    const std::string outcome = reinterpret_cast<const char*>(sqlite3_column_text(s, 5));
    ++report.attempts;
    if (task == last) {
      ++report.retried;
      if (start < lastEnd)
        report.problems.push_back("task " + std::to_string(task.first) + "/" + std::to_string(task.second) + " attempt " +
                                  std::to_string(attempt) + " started before the one before it ended");
    }
    if (outcome == "running") report.problems.push_back("an attempt of " + std::to_string(task.first) + " still runs");
    if (outcome == "done" && ++doneCount[task] > 1)
      report.problems.push_back("task " + std::to_string(task.first) + "/" + std::to_string(task.second) + " ran twice");
    last = task, lastEnd = end;
  }
  sqlite3_finalize(s);
  int jobsInQueue = 0;
  sqlite3_prepare_v2(h, "SELECT COUNT(*) FROM jobs", -1, &s, nullptr);
  if (sqlite3_step(s) == SQLITE_ROW) jobsInQueue = sqlite3_column_int(s, 0);
  sqlite3_finalize(s);
  sqlite3_close(h);
  if (jobsInQueue != int(report.jobs.size()))
    report.problems.push_back(std::to_string(jobsInQueue) + " jobs in the queue for " + std::to_string(report.jobs.size()) +
                              " submits");
}

// Flat: the last fifth of the samples holds at most the first fifth's peak plus a margin.
inline void checkFlat(SoakReport& report) {
  const size_t n = report.samples.size(), fifth = std::max<size_t>(1, n / 5);
  if (n < 5) {
    report.problems.push_back("too few samples of the scheduler (" + std::to_string(n) + ")");
    return;
  }
  uint64_t firstRss = 0, lastRss = 0;
  int firstFds = 0, lastFds = 0;
  for (size_t i = 0; i < fifth; ++i) firstRss = std::max(firstRss, report.samples[i].rss), firstFds = std::max(firstFds, report.samples[i].fds);
  for (size_t i = n - fifth; i < n; ++i) lastRss = std::max(lastRss, report.samples[i].rss), lastFds = std::max(lastFds, report.samples[i].fds);
  const uint64_t rssMargin = std::max<uint64_t>(8u << 20, firstRss / 5);
  if (lastRss > firstRss + rssMargin)
    report.problems.push_back("the scheduler's memory grew: " + std::to_string(firstRss >> 20) + " MiB in the first fifth, " +
                              std::to_string(lastRss >> 20) + " MiB in the last");
  if (lastFds > firstFds + 8)
    report.problems.push_back("the scheduler's open files grew: " + std::to_string(firstFds) + " in the first fifth, " +
                              std::to_string(lastFds) + " in the last");
}

}  // namespace soak

// Runs the soak on a farm of warm sessions (2 ranks, tasks of 1 rank).
inline SoakReport runSoak(const std::string& name, const SoakOptions& o) {
  Farm farm(name, {"--sessions", "--ranks", "2", "--ranks-per-task", "1", "--max-attempts", "4"});
  const std::map<int, std::vector<uint8_t>> expected = soak::references(farm.dir);
  farm.start({"--chunk-frames", "4"});  // the harness's --stop-after 600 bounds the scheduler
  SoakReport report;
  report.jobs.resize(size_t(o.jobs));
  std::vector<std::vector<size_t>> mine(size_t(o.clients));
  std::vector<std::vector<double>> at(size_t(o.clients));
  for (int j = 0; j < o.jobs; ++j) {
    report.jobs[size_t(j)].client = j % o.clients;
    report.jobs[size_t(j)].variant = soak::variantOf(j);
    mine[size_t(j % o.clients)].push_back(size_t(j));
    at[size_t(j % o.clients)].push_back(o.seconds * j / o.jobs);
  }
  const pid_t scheduler = farm.schedulerPid();
  std::mutex mutex;
  std::atomic<bool> submitting{true};
  const double t0 = soak::wallSeconds(), until = t0 + o.seconds + o.drainSeconds;
  std::vector<std::thread> clients;
  for (int c = 0; c < o.clients; ++c)
    clients.emplace_back([&, c] {
      soak::Client client(farm, c % 2 ? "bob" : "alice");
      client.run(report.jobs, mine[size_t(c)], at[size_t(c)], t0, until, mutex);
    });
  std::thread watcher([&] {  // kills, and the scheduler's samples
    std::mt19937 random(o.seed);
    std::exponential_distribution<double> gap(o.killEvery > 0 ? 1 / o.killEvery : 1);
    double nextKill = o.killEvery > 0 ? gap(random) : 1e18, nextSample = 0;
    while (submitting) {
      const double now = soak::wallSeconds() - t0;
      if (now >= nextSample) {
        report.samples.push_back({now, MemoryProbe::residentBytes(scheduler), soak::openFiles(scheduler)});
        nextSample = now + 1;
      }
      if (now >= nextKill && now < o.seconds) {
        // This farm's sessions: their command lines name its session endpoint (kept beside their records).
        std::string endpoint;
        std::ifstream(farm.dir / "out" / "sessions" / "endpoint") >> endpoint;
        std::vector<pid_t> ranks;
        for (pid_t p : endpoint.empty() ? std::vector<pid_t>{} : processesMentioning(endpoint + " ", {"--serve"}))
          if (readProcFile(p, "comm").rfind("farm-render", 0) == 0) ranks.push_back(p);
        if (!ranks.empty()) {
          ::kill(ranks[random() % ranks.size()], SIGKILL);
          ++report.kills;
        }
        nextKill = now + gap(random);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  for (std::thread& t : clients) t.join();
  submitting = false;
  watcher.join();
  report.wall = soak::wallSeconds() - t0;

  std::vector<double> latency;
  for (const SoakJob& j : report.jobs) {
    const std::string which = "job " + (j.id.empty() ? "(unsubmitted)" : j.id) + " (client " + std::to_string(j.client) + ")";
    if (j.id.empty()) {
      report.problems.push_back(which + ": " + (j.state.empty() ? "no answer to its submit" : j.state + ": " + j.error));
      continue;
    }
    if (j.ended < 0) {
      report.problems.push_back(which + ": did not end within the soak");
      continue;
    }
    latency.push_back(j.ended - j.submitted);
    if (j.state == "failed") {
      ++report.failed;
      if (j.error.empty()) report.problems.push_back(which + ": failed without a reason");
      continue;
    }
    if (j.state != "done") {
      report.problems.push_back(which + ": ended " + j.state + (j.error.empty() ? "" : ": " + j.error));
      continue;
    }
    ++report.done;
    const fs::path result = farm.jobFolder(j.id) / soak::variantOutput(j.variant);
    try {
      if (soak::pixelsOf(result) != expected.at(j.variant))
        report.problems.push_back(which + ": its output differs from the cold run of the same job");
    } catch (const std::exception& e) {
      report.problems.push_back(which + ": its output cannot be read: " + e.what());
    }
  }
  report.p50 = soak::percentile(latency, 0.5);
  report.p99 = soak::percentile(latency, 0.99);
  for (const SoakJob& j : report.jobs)
    if (j.ended >= 0 && (report.slowest.id.empty() || j.ended - j.submitted > report.slowest.ended - report.slowest.submitted))
      report.slowest = j;
  soak::checkAttempts(farm.dir / "queue.sqlite", report);
  soak::checkFlat(report);
  soak::checkSessions(farm.schedulerLog(), 2, report);
  if (!farm.schedulerRunning()) report.problems.push_back("the scheduler died");
  return report;
}

}  // namespace farmtest
