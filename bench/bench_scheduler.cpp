// The front door's costs, measured with a real farm-scheduler on loopback
// (CURVE on), real farm-render launches under mpirun and a client in this
// process (no farm-client start-up in the numbers):
//   1. submit-to-first-progress latency: submit answered, first task running,
//      first frame done (median, min, max over --latency-runs jobs), for a
//      short video of a 256^3 generated volume into 512^2 (the issue's goal);
//   2. throughput of tiny jobs through the queue (N one-task image jobs);
//   3. what chunking costs: one video as one task against chunks of --chunk
//      frames, on 2 ranks, with each assembly (final encode, concatenation;
//      the final encode beside the chunks, the default, and explicitly after
//      the last chunk and beside them: chunks-encode-warm-serial and
//      chunks-encode-warm-overlap);
//   5. the memory budget of warm sessions: 3 datasets cycling through 2
//      session slots under --session-memory, the sessions' summed resident
//      set sampled every 20 ms, evictions counted from the scheduler's log;
//   4. the seams: every frame of each assembled video against the rendered
//      frames (the lossless segments), the frames just after a chunk boundary
//      apart.
// 1 and 2 also run through the CLI, one farm-client process per command as a
// user runs it (a still's submit --watch; tiny jobs' submit --watch two at a
// time), with what a farm-client process costs by itself.
// 1-3 run cold (--no-sessions: a farm-render launch per task) and warm
// (--sessions: tasks in farm-render --serve sessions), in the same run; the
// warm latency and tiny-job runs start their sessions with warm-up jobs first.
//
//   build/release/bench/bench_scheduler [--frames 200] [--chunk 25] [--size 640x360]
//       [--latency-size 512x512] [--latency-resolution 256] [--latency-frames 10]
#include <sqlite3.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <atomic>
#include <fstream>
#include <map>
#include <thread>
#include <zmq.hpp>

#include "bench/bench_args.h"
#include "farm/image/image.h"
#include "farm/video/video_probe.h"
#include "farm/video/video_reader.h"
#include "proto/curve_keys.h"
#include "proto/wire.h"
#include "tests/scheduler/farm_harness.h"

using namespace farmtest;
namespace pb = volfarm::wire;

namespace {

double wall() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

// A client of the wire in this process.
class Client {
 public:
  explicit Client(const Farm& farm) : socket_(context_, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::linger, 0);
    wire::makeCurveClient(socket_, wire::readPublicKey((farm.keys / "server.pub").string()),
                          wire::readKeyPair((farm.dir / "alice").string(), "client"));
    socket_.connect(farm.endpoint);
  }
  pb::ServerReply next(uint64_t id, double seconds = 600) {
    const auto start = Clock::now();
    while (since(start) < seconds) {
      zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, std::chrono::milliseconds(100)) <= 0) continue;
      zmq::message_t m;
      (void)socket_.recv(m);
      pb::ServerReply r;
      if (r.ParseFromArray(m.data(), int(m.size())) && r.request_id() == id) return r;
    }
    throw std::runtime_error("no answer from the scheduler");
  }
  uint64_t send(pb::ClientRequest r) {
    r.set_protocol_version(wire::kProtocolVersion);
    r.set_request_id(++id_);
    const std::string b = wire::encode(r);
    socket_.send(zmq::buffer(b), zmq::send_flags::none);
    return id_;
  }
  std::string submit(const std::string& xml, int chunk) {
    pb::ClientRequest r;
    r.mutable_submit()->set_job_xml(xml);
    r.mutable_submit()->set_file_name("bench.xml");
    r.mutable_submit()->set_chunk_frames(chunk);
    r.mutable_submit()->set_client_request_id(std::to_string(wall()) + "-" + std::to_string(id_));
    const pb::ServerReply reply = next(send(r));
    if (!reply.has_submitted()) throw std::runtime_error("refused: " + reply.error().message());
    return reply.submitted().job_id();
  }
  // Watches until the job ends; `onEvent` sees every event.
  pb::JobStatus watch(const std::string& job, const std::function<void(const pb::JobStatus&)>& onEvent = {}) {
    pb::ClientRequest r;
    r.mutable_watch()->set_job_id(job);
    const uint64_t id = send(r);
    for (;;) {
      const pb::ServerReply e = next(id);
      if (!e.has_progress()) throw std::runtime_error("watch: " + e.error().message());
      if (onEvent) onEvent(e.progress().job());
      if (e.progress().final()) return e.progress().job();
    }
  }

 private:
  zmq::context_t context_{1};
  zmq::socket_t socket_;
  uint64_t id_ = 0;
};

// `estimate`: the job's default accuracy estimate (its pilot renders before the first frame).
std::string videoJob(int frames, int w, int h, int resolution, bool estimate = true) {
  char xml[2048];
  std::snprintf(xml, sizeof xml, R"(<job kind="video" name="bench-video">
  <dataset source="gen:taylor-green" resolution="%d" timesteps="4"/>
  <quality step="0.75"%s/>
  <effects time-blend="true"/>
  <transfer curves="6" sigma="0.04"/>
  <video width="%d" height="%d" fps="25" duration="%g" bitrate="4M"/>
  <keyframe azimuth="20" zenith="70" zoom="1.1" time="0">
    <range index="2" color="#2a6fdb" alpha="0.1"/><range index="4" color="#f2c14e" alpha="0.6"/>
    <annotation>start</annotation>
  </keyframe>
  <keyframe azimuth="200" zenith="50" zoom="1.3" time="3" interpolation="smooth">
    <range index="3" color="#76b041" alpha="0.5"/><range index="5" color="#e4572e" alpha="0.9"/>
    <annotation>end</annotation>
  </keyframe>
</job>
)",
                resolution, estimate ? "" : " estimate=\"false\"", w, h, frames / 25.0);
  return xml;
}

// One image job of a generated dataset at `resolution`^3 (the memory section's three datasets).
std::string datasetImage(const std::string& source, int resolution, int i) {
  return R"(<job kind="image" name="memory-)" + std::to_string(i) + R"(">
  <dataset source="gen:)" + source + R"(" resolution=")" + std::to_string(resolution) + R"("/>
  <image width="256" height="256"/>
  <keyframe azimuth=")" + std::to_string(i * 23 % 360) + R"("/>
</job>
)";
}

std::string tinyImage(int i) {
  return R"(<job kind="image" name="tiny-)" + std::to_string(i) + R"(">
  <dataset source="gen:marschner-lobb" resolution="16"/>
  <image width="16" height="16"/>
  <keyframe azimuth=")" + std::to_string(i * 7 % 360) + R"("/>
</job>
)";
}

// Task durations of a job from the queue's attempts table.
// Each done task's attempt: (start, end), wall seconds.
std::map<int, std::pair<double, double>> taskTimes(const fs::path& db, const std::string& job) {
  std::map<int, std::pair<double, double>> out;
  sqlite3* h = nullptr;
  sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h, "SELECT idx, started_at, ended_at FROM attempts WHERE job_id = ? AND outcome = 'done'", -1, &s,
                     nullptr);
  sqlite3_bind_int(s, 1, std::stoi(job));
  while (sqlite3_step(s) == SQLITE_ROW)
    out[sqlite3_column_int(s, 0)] = {sqlite3_column_double(s, 1), sqlite3_column_double(s, 2)};
  sqlite3_finalize(s);
  sqlite3_close(h);
  return out;
}

std::vector<farm::ImageRGB8> framesOf(const std::vector<fs::path>& videos) {
  std::vector<farm::ImageRGB8> all;
  for (const fs::path& v : videos) {
    farm::VideoFrameReader reader(v.string());
    farm::ImageRGB8 f;
    while (reader.next(f)) all.push_back(f);
  }
  return all;
}

double psnr(const farm::ImageRGB8& a, const farm::ImageRGB8& b) {
  double sum = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) sum += std::pow(double(a.rgb[i]) - double(b.rgb[i]), 2);
  return sum > 0 ? 10 * std::log10(255.0 * 255.0 * double(a.rgb.size()) / sum) : 99;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// A still through the CLI: one 320x180 frame of the video's dataset (64^3).
std::string stillImage(int i) {
  return R"(<job kind="image" name="still-)" + std::to_string(i) + R"(">
  <dataset source="gen:taylor-green" resolution="64" timesteps="4"/>
  <image width="320" height="180"/>
  <keyframe azimuth=")" + std::to_string(20 + i * 31 % 360) + R"(" zenith="65"/>
</job>
)";
}

// farm-client as a user runs it: one process per command, its wall time from exec to exit.
double cliSeconds(const Farm& farm, const std::vector<std::string>& args) {
  const Outcome r = farm.client(args);
  if (r.exitCode != 0) throw std::runtime_error("farm-client " + args[0] + " failed: " + r.err + r.out);
  return r.seconds;
}

fs::path jobFile(const Farm& farm, const std::string& name, const std::string& xml) {
  const fs::path f = farm.dir / (name + ".xml");
  writeFile(f, xml);
  return f;
}

struct VideoRun {
  std::string label;
  int tasks = 0;
  double wall = 0, renderTasks = 0, assembly = 0;
  double afterChunks = 0;  // the assembly's end after the last chunk's (all of it without the overlap)
  fs::path result;
  std::vector<fs::path> segments;  // raw or lossless, kept
};

VideoRun videoRun(const std::string& label, const std::vector<std::string>& args, const std::string& xml, int chunk) {
  Farm farm("bench-" + label, args);
  farm.start({"--keep-task-outputs"});
  Client c(farm);
  VideoRun r;
  r.label = label;
  const double start = wall();
  const std::string job = c.submit(xml, chunk);
  const pb::JobStatus end = c.watch(job);
  r.wall = wall() - start;
  if (end.state() != pb::DONE) throw std::runtime_error(label + ": the job " + wire::stateName(end.state()) + ": " + end.error());
  const std::map<int, std::pair<double, double>> tasks = taskTimes(farm.dir / "queue.sqlite", job);
  r.tasks = int(tasks.size());
  double lastChunkEnd = 0;
  for (const auto& [i, t] : tasks) {
    const bool assembly = i + 1 == int(tasks.size()) && tasks.size() > 1;
    (assembly ? r.assembly : r.renderTasks) += t.second - t.first;
    if (assembly) r.afterChunks = t.second - lastChunkEnd;
    else lastChunkEnd = std::max(lastChunkEnd, t.second);
  }
  // Keep what the seam table needs beyond the farm's life.
  const fs::path keep = fs::temp_directory_path() / ("volfarm-bench-" + label + "-" + std::to_string(getpid()));
  fs::remove_all(keep);
  fs::create_directories(keep);
  r.result = keep / "result.mkv";
  fs::copy_file(farm.jobFolder(job) / "bench-video.mkv", r.result);
  for (int i = 0;; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "segment-%04d.mkv", i);
    const fs::path seg = farm.jobFolder(job) / "tasks" / name;
    if (!fs::exists(seg)) break;
    r.segments.push_back(keep / name);
    fs::copy_file(seg, r.segments.back());
  }
  std::fprintf(stderr, "  %s: %.1f s\n", label.c_str(), r.wall);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"farm-scheduler benchmark: latency, tiny-job throughput, the cost of chunking"};
  int frames = 200, chunk = 25, resolution = 64, tinyJobs = 20, latencyRuns = 5, repeat = 2, memoryJobs = 12,
      memoryResolution = 192, latencyResolution = 256, latencyFrames = 10;
  std::string size = "640x360", memoryBudgets = "256M,640M", memoryHold = "64M", latencySize = "512x512";
  app.add_option("--frames", frames, "video length in frames");
  app.add_option("--chunk", chunk, "frames per chunk");
  app.add_option("--size", size, "video frame size");
  app.add_option("--resolution", resolution, "Taylor-Green voxels per axis");
  app.add_option("--tiny-jobs", tinyJobs, "one-task image jobs for the throughput");
  app.add_option("--latency-runs", latencyRuns, "jobs for the latency");
  app.add_option("--latency-size", latencySize, "frame size of the latency's videos");
  app.add_option("--latency-resolution", latencyResolution, "Taylor-Green voxels per axis of the latency's videos");
  app.add_option("--latency-frames", latencyFrames, "frames of each latency video");
  bool latencyEstimate = true;
  app.add_option("--latency-estimate", latencyEstimate,
                 "the latency videos' accuracy estimate (false: <quality estimate=\"false\">, no pilot before the first frame)");
  bool memoryOnly = false;
  app.add_flag("--memory-only", memoryOnly, "only the memory budget's section");
  app.add_option("--memory-jobs", memoryJobs, "image jobs cycling through 3 datasets for the memory budget (0: none)");
  app.add_option("--memory-resolution", memoryResolution, "voxels per axis of those datasets");
  app.add_option("--memory-budget", memoryBudgets, "--session-memory of that farm, one run each (comma-separated)");
  app.add_option("--memory-hold", memoryHold, "--session-hold of that farm");
  app.add_option("--repeat", repeat, "rounds of the video runs (interleaved: a shared machine drifts; 0: none)");
  std::string videoRuns =
      "chunks-encode,chunks-concat,chunks-encode-warm,chunks-encode-warm-serial,chunks-encode-warm-overlap,chunks-concat-warm";
  app.add_option("--video-runs", videoRuns, "the chunked runs beside one-task (comma-separated)")->capture_default_str();
  bool skipLatency = false;
  app.add_flag("--skip-latency", skipLatency, "leave out the latency and tiny-job sections");
  CLI11_PARSE(app, argc, argv);
  videoRuns += ",";
  const std::vector<bench::FrameSize> sizes = bench::parseSizes(size);
  if (sizes.empty()) return 2;
  const int w = sizes[0].w, h = sizes[0].h;
  const std::vector<bench::FrameSize> latencySizes = bench::parseSizes(latencySize);
  if (latencySizes.empty()) return 2;
  const int lw = latencySizes[0].w, lh = latencySizes[0].h;
  std::printf("bench_scheduler: %d-frame video %dx%d (Taylor-Green %d^3), chunks of %d, %d tiny jobs, on %u cores\n\n",
              frames, w, h, resolution, chunk, tinyJobs, std::thread::hardware_concurrency());

  // 5. The memory budget (first, so that --memory-only is quick).
  std::printf("Memory budget of warm sessions (%d one-task 256x256 image jobs, one at a time, cycling through 3 "
              "generated %d^3 datasets; 2 session slots of 1 rank; --session-hold %s; the sessions' processes, mpirun "
              "included, sampled every 20 ms):\n\n", memoryJobs, memoryResolution, memoryHold.c_str());
  std::printf("| --session-memory | jobs done | s | sessions started | evicted for memory | evicted for ranks | ran cold (no room) | "
              "peak of the sessions MiB |\n|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (size_t from = 0; memoryJobs > 0 && from < memoryBudgets.size();) {
    const size_t comma = std::min(memoryBudgets.find(',', from), memoryBudgets.size());
    const std::string memoryBudget = memoryBudgets.substr(from, comma - from);
    from = comma + 1;
    Farm farm("bench-memory", {"--ranks", "2", "--ranks-per-task", "1", "--sessions", "--session-memory", memoryBudget,
                               "--session-hold", memoryHold});
    farm.start();
    Client c(farm);
    // The session endpoint (kept beside the sessions' records) is in every session's command line.
    std::string endpoint;
    std::ifstream(farm.dir / "out" / "sessions" / "endpoint") >> endpoint;
    MemoryProbe probe(endpoint);
    const std::vector<std::string> sources = {"marschner-lobb", "taylor-green", "sphere-shells"};
    const double t0 = wall();
    int done = 0;
    for (int i = 0; i < memoryJobs; ++i) {
      const pb::JobStatus s = c.watch(c.submit(datasetImage(sources[size_t(i) % 3], memoryResolution, i), 0));
      done += s.state() == pb::DONE;
    }
    const double seconds = wall() - t0;
    const std::string log = farm.schedulerLog();
    std::printf("| %s | %d/%d | %.1f | %zu | %zu | %zu | %zu | %.0f |\n", memoryBudget.c_str(), done, memoryJobs, seconds,
                countOf(log, ": started for "), countOf(log, "evicted for a session of") + countOf(log, "evicted as "),
                countOf(log, "the sessions hold all"), countOf(log, "no room in the session memory budget"),
                double(probe.peakBytes()) / 1048576);
  }
  std::printf("\n");
  if (memoryOnly) return 0;

  if (!skipLatency) {
    // 1. Latency, cold and warm.
    auto row = [](const std::string& what, const std::vector<double>& v) {
      std::printf("| %-44s | %8.1f | %8.1f | %8.1f |\n", what.c_str(), 1e3 * median(v),
                  1e3 * *std::min_element(v.begin(), v.end()), 1e3 * *std::max_element(v.begin(), v.end()));
    };
    std::printf("Submit-to-first-progress latency (%d jobs, each a %d-frame video of Taylor-Green %d^3 into %dx%d%s, "
                "1 task of 2 ranks; the CLI's still: 320x180 of 64^3):\n\n",
                latencyRuns, latencyFrames, latencyResolution, lw, lh, latencyEstimate ? "" : " without the accuracy estimate");
    std::printf("| %-44s | %8s | %8s | %8s |\n|---|---:|---:|---:|\n", "from submit to", "median ms", "min ms", "max ms");
    for (const bool warm : {false, true}) {
      Farm farm(warm ? "bench-latency-warm" : "bench-latency", {warm ? "--sessions" : "--no-sessions"});
      farm.start();
      Client c(farm);
      const std::string latencyVideo = videoJob(latencyFrames, lw, lh, latencyResolution, latencyEstimate);
      if (warm) c.watch(c.submit(latencyVideo, latencyFrames));  // starts the session, which holds the volume
      std::vector<double> accepted, running, progress;
      for (int i = 0; i < latencyRuns; ++i) {
        const double t0 = wall();
        const std::string job = c.submit(latencyVideo, latencyFrames);
        accepted.push_back(wall() - t0);
        double tRun = -1, tProgress = -1;
        c.watch(job, [&](const pb::JobStatus& s) {
          if (tRun < 0 && s.state() == pb::RUNNING) tRun = wall() - t0;
          if (tProgress < 0 && s.done() > 0) tProgress = wall() - t0;
        });
        running.push_back(tRun);
        progress.push_back(tProgress);
      }
      const std::string how = warm ? ", warm session" : ", cold launch";
      row("submit answered (parsed, queued)" + how, accepted);
      row("job running (task launched)" + how, running);
      row("first frame done (progress event)" + how, progress);
      // Through the CLI: a still (320x180 of 64^3), `farm-client submit --watch` from exec to exit.
      if (warm) c.watch(c.submit(stillImage(99), 0));  // a session holds its volume
      std::vector<double> still;
      for (int i = 0; i < latencyRuns; ++i)
        still.push_back(cliSeconds(farm, {"submit", jobFile(farm, "still-" + std::to_string(i), stillImage(i)).string(), "--watch"}));
      row("a still done: farm-client submit --watch" + how, still);
      if (warm) {  // what a farm-client process costs before and with its connection
        std::vector<double> version, list;
        for (int i = 0; i < latencyRuns; ++i) {
          version.push_back(cliSeconds(farm, {"--version"}));
          list.push_back(cliSeconds(farm, {"list"}));
        }
        row("farm-client --version (the process alone)", version);
        row("farm-client list (process, CURVE, one answer)", list);
      }
    }
    std::printf("\n");

    // 2. Tiny jobs, cold and warm.
    std::printf("Tiny jobs through the queue (%d one-task 16x16 image jobs, 2 tasks of 1 rank at once):\n\n", tinyJobs);
    std::printf("| path | submits answered | all done s | throughput jobs/s | s per job per slot |\n|---|---:|---:|---:|---:|\n");
    for (const bool warm : {false, true}) {
      Farm farm(warm ? "bench-tiny-warm" : "bench-tiny", {"--ranks", "2", "--ranks-per-task", "1", warm ? "--sessions" : "--no-sessions"});
      farm.start();
      Client c(farm);
      if (warm) {  // two sessions of one rank: both slots
        const std::string a = c.submit(tinyImage(1000), 0), b = c.submit(tinyImage(1001), 0);
        c.watch(a), c.watch(b);
      }
      const double t0 = wall();
      std::vector<std::string> jobs;
      for (int i = 0; i < tinyJobs; ++i) jobs.push_back(c.submit(tinyImage(i), 0));
      const double submitted = wall() - t0;
      for (const std::string& j : jobs) c.watch(j);
      const double all = wall() - t0;
      std::printf("| %s | %.1f ms each (%.0f/s) | %.1f | %.2f | %.2f |\n", warm ? "warm sessions" : "cold launches",
                  1e3 * submitted / tinyJobs, tinyJobs / submitted, all, tinyJobs / all, 2 * all / tinyJobs);
      // Through the CLI, one farm-client process per command: `submit --watch`, two at a time (one per slot).
      std::vector<fs::path> files;
      for (int i = 0; i < tinyJobs; ++i) files.push_back(jobFile(farm, "tiny-" + std::to_string(i), tinyImage(i)));
      const double c0 = wall();
      std::atomic<int> nextJob{0};
      std::vector<std::thread> users;
      for (int u = 0; u < 2; ++u)
        users.emplace_back([&] {
          for (int i; (i = nextJob++) < tinyJobs;) cliSeconds(farm, {"submit", files[size_t(i)].string(), "--watch"});
        });
      for (std::thread& t : users) t.join();
      const double cliAll = wall() - c0;
      std::printf("| %s, farm-client submit --watch (2 at a time) | - | %.1f | %.2f | %.2f |\n",
                  warm ? "warm sessions" : "cold launches", cliAll, tinyJobs / cliAll, 2 * cliAll / tinyJobs);
    }
    std::printf("\n");
  }

  // 3. Chunking, and 4. seams (--repeat 0: skipped).
  if (repeat <= 0) return 0;
  const std::string xml = videoJob(frames, w, h, resolution);
  std::vector<VideoRun> runs;  // the last round's, for the seams
  std::map<std::string, std::vector<double>> walls, renders, assemblies, afters;
  for (int round = 0; round < repeat; ++round) {
    for (const VideoRun& r : runs) fs::remove_all(r.result.parent_path());
    runs.clear();
    const auto wanted = [&](const std::string& label) { return videoRuns.find(label) != std::string::npos; };
    runs.push_back(videoRun("one-task", {"--no-sessions"}, xml, frames));
    if (wanted("chunks-encode,")) runs.push_back(videoRun("chunks-encode", {"--no-sessions", "--video-assembly", "encode"}, xml, chunk));
    if (wanted("chunks-concat,")) runs.push_back(videoRun("chunks-concat", {"--no-sessions", "--video-assembly", "concat"}, xml, chunk));
    if (wanted("chunks-encode-warm,"))
      runs.push_back(videoRun("chunks-encode-warm", {"--sessions", "--video-assembly", "encode"}, xml, chunk));
    // The final encode after the last chunk, and beside the chunks (--assembly-overlap, the default).
    if (wanted("chunks-encode-warm-serial,"))
      runs.push_back(videoRun("chunks-encode-warm-serial",
                              {"--sessions", "--video-assembly", "encode", "--no-assembly-overlap"}, xml, chunk));
    if (wanted("chunks-encode-warm-overlap,"))
      runs.push_back(videoRun("chunks-encode-warm-overlap",
                              {"--sessions", "--video-assembly", "encode", "--assembly-overlap"}, xml, chunk));
    if (wanted("chunks-concat-warm,"))
      runs.push_back(videoRun("chunks-concat-warm", {"--sessions", "--video-assembly", "concat"}, xml, chunk));
    for (const VideoRun& r : runs) {
      walls[r.label].push_back(r.wall);
      renders[r.label].push_back(r.renderTasks);
      assemblies[r.label].push_back(r.assembly);
      afters[r.label].push_back(r.afterChunks);
    }
  }
  auto range = [](const std::vector<double>& v, const char* format) {
    char a[32], b[32];
    std::snprintf(a, sizeof a, format, *std::min_element(v.begin(), v.end()));
    std::snprintf(b, sizeof b, format, *std::max_element(v.begin(), v.end()));
    return v.size() > 1 ? std::string(a) + "-" + b : std::string(a);
  };
  const double oneTask = *std::min_element(walls["one-task"].begin(), walls["one-task"].end());
  std::printf("What chunking costs: a %d-frame video on 2 ranks (ranks per task 2, one task at a time), %d round(s) "
              "(min-max); cold launches, and the final encode with warm sessions (chunks-encode-warm: one session "
              "started by the first chunk):\n\n", frames, repeat);
  std::printf("| run | tasks | submit to done s | render tasks s | assembly s | assembly after the last chunk s | "
              "best vs best one task |\n|---|---:|---:|---:|---:|---:|---:|\n");
  for (const VideoRun& r : runs)
    std::printf("| %s | %d | %s | %s | %s | %s | %.2fx |\n", r.label.c_str(), r.tasks, range(walls[r.label], "%.1f").c_str(),
                range(renders[r.label], "%.1f").c_str(), range(assemblies[r.label], "%.2f").c_str(),
                range(afters[r.label], "%.2f").c_str(),
                *std::min_element(walls[r.label].begin(), walls[r.label].end()) / oneTask);

  const auto chunked = std::find_if(runs.begin(), runs.end(), [](const VideoRun& r) { return !r.segments.empty(); });
  if (chunked == runs.end()) return 0;
  const std::vector<farm::ImageRGB8> truth = framesOf(chunked->segments);  // the rendered frames, as the segments hold them
  std::printf("\nSeams: each video's frames against the rendered frames as the segments hold them (raw segments: the "
              "final encoder's yuv420p input, lossless ones: the RGB frames; PSNR dB, RGB; 'boundary' = the first frame of "
              "every chunk but the first):\n\n");
  std::printf("| video | bytes | mean | min | boundary frames mean | other frames mean |\n|---|---:|---:|---:|---:|---:|\n");
  for (const VideoRun& r : runs) {
    const std::vector<farm::ImageRGB8> f = framesOf({r.result});
    if (f.size() != truth.size()) {
      std::printf("| %s | frame count %zu, expected %zu |\n", r.label.c_str(), f.size(), truth.size());
      continue;
    }
    double sum = 0, least = 1e9, boundary = 0, other = 0;
    int nb = 0, no = 0;
    for (size_t i = 0; i < f.size(); ++i) {
      const double p = psnr(f[i], truth[i]);
      sum += p;
      least = std::min(least, p);
      if (i > 0 && int(i) % chunk == 0) boundary += p, ++nb;
      else other += p, ++no;
    }
    std::printf("| %s | %ju | %.2f | %.2f | %.2f | %.2f |\n", r.label.c_str(), uintmax_t(fs::file_size(r.result)),
                sum / double(f.size()), least, nb ? boundary / nb : 0, no ? other / no : 0);
  }
  std::printf("\n(one-task, chunks-encode and chunks-encode-warm decode to the same frames: the final encode sees the "
              "same frames; the bytes column says whether the files are the same too.)\n");
  for (const VideoRun& r : runs) fs::remove_all(r.result.parent_path());
  return 0;
}
