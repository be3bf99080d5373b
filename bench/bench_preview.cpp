// What the live preview costs a job (docs/scheduler.md, "Live preview"), on
// the path a user's job takes: a real farm-scheduler on loopback (CURVE on),
// farm-render under mpirun on 2 ranks, `farm-client watch --preview FILE`.
//   1. the same one-task video job, alternately on a farm with previews and
//      on one started with --no-previews (ABBA order), the task's time from
//      the queue's attempts table: the ratio with / without;
//   2. the preview's own work, timed on the job's real frames: the shrink
//      (rank 0's main thread, between frames) and the PNG (the reporter's
//      thread), and its bytes on the wire; at one a second that is a bound
//      on its share of the job that noise in (1) cannot hide.
//
//   build/release/bench/bench_preview [--frames 150] [--size 640x360] [--pairs 3]
#include <sqlite3.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <regex>

#include "bench/bench_report.h"
#include "farm/image/image_io.h"
#include "farm/image/preview_image.h"
#include "farm/video/video_reader.h"
#include "tests/scheduler/farm_harness.h"

using namespace farmtest;

namespace {

// A turntable of the Taylor-Green vortex through its time steps (three keyframes).
std::string videoJob(int frames, int w, int h, int resolution) {
  const std::string size = "width=\"" + std::to_string(w) + "\" height=\"" + std::to_string(h) + "\"";
  return "<job kind=\"video\" name=\"preview-bench\">\n"
         "  <dataset source=\"gen:taylor-green\" resolution=\"" + std::to_string(resolution) + "\" timesteps=\"4\"/>\n"
         "  <quality step=\"0.75\"/>\n  <transfer curves=\"5\" sigma=\"0.05\"/>\n"
         "  <video " + size + " fps=\"25\" duration=\"" + std::to_string(frames / 25.0) + "\" bitrate=\"4M\"/>\n"
         "  <keyframe azimuth=\"0\" zenith=\"60\" time=\"0\"><range index=\"1\" color=\"#3b8bd9\" alpha=\"0.4\"/>"
         "<range index=\"3\" color=\"#f0a030\" alpha=\"0.8\"/></keyframe>\n"
         "  <keyframe azimuth=\"180\" zenith=\"80\" time=\"1.5\"/>\n"
         "  <keyframe azimuth=\"350\" zenith=\"60\" time=\"3\"/>\n"
         "</job>\n";
}

// The job's one render task: its attempt's seconds, as the queue recorded them.
double taskSeconds(const fs::path& db, const std::string& job) {
  sqlite3* h = nullptr;
  sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h, "SELECT ended_at - started_at FROM attempts WHERE job_id = ? AND outcome = 'done' AND idx = 0",
                     -1, &s, nullptr);
  sqlite3_bind_int(s, 1, std::stoi(job));
  const double seconds = sqlite3_step(s) == SQLITE_ROW ? sqlite3_column_double(s, 0) : -1;
  sqlite3_finalize(s);
  sqlite3_close(h);
  if (seconds < 0) throw std::runtime_error("job " + job + ": no done attempt of task 0");
  return seconds;
}

struct Sitting {
  double seconds = 0;
  int previews = 0;
};

Sitting runJob(Farm& farm, const std::string& xml, bool preview) {
  const std::string id = farm.submit(xml, {"--chunk", "100000"});
  const fs::path file = farm.dir / ("live-" + id + ".png");
  std::vector<std::string> args = {"watch", id};
  if (preview) args.insert(args.end(), {"--preview", file.string()});
  const Outcome r = farm.client(args, "alice", 1200);
  if (r.exitCode != 0) throw std::runtime_error("job " + id + ": " + r.err);
  Sitting s;
  s.seconds = taskSeconds(farm.dir / "queue.sqlite", id);
  std::smatch m;
  if (std::regex_search(r.err, m, std::regex(R"(\((\d+) updates\))"))) s.previews = std::stoi(m[1]);
  if (preview && !fs::exists(file)) throw std::runtime_error("job " + id + ": no preview file");
  return s;
}

template <class F>
double millisecondsEach(int n, F f) {
  const auto start = Clock::now();
  for (int i = 0; i < n; ++i) f(i);
  return 1e3 * since(start) / n;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_preview: what the live preview costs a video job through the front door"};
  int frames = 150, pairs = 3, resolution = 64;
  std::string size = "640x360";
  app.add_option("--frames", frames, "frames of the video (one task)");
  app.add_option("--size", size, "frame size WxH");
  app.add_option("--pairs", pairs, "sittings of each kind (ABBA order)");
  app.add_option("--resolution", resolution, "edge of the generated volume");
  CLI11_PARSE(app, argc, argv);
  int w = 0, h = 0;
  if (std::sscanf(size.c_str(), "%dx%d", &w, &h) != 2) return 2;
  const std::string xml = videoJob(frames, w, h, resolution);

  Farm on("bench-preview-on"), off("bench-preview-off", {"--no-previews"});
  on.start();
  off.start();
  const std::string loadBefore = bench::loadAverage();
  std::vector<double> withPreview, without, ratios;
  std::vector<int> previews;
  std::printf("live preview through the front door: %d frames %dx%d, one task on 2 ranks (1 thread each), %d^3 volume\n",
              frames, w, h, resolution);
  std::printf("load average before: %s\n\n", loadBefore.c_str());
  std::printf("%-8s %-7s %10s %9s\n", "sitting", "preview", "task s", "previews");
  for (int p = 0; p < pairs; ++p) {
    double a = 0, b = 0;
    for (int k = 0; k < 2; ++k) {
      const bool preview = (p % 2 == 0) == (k == 0);  // ABBA
      const Sitting s = runJob(preview ? on : off, xml, preview);
      (preview ? a : b) = s.seconds;
      if (preview) previews.push_back(s.previews);
      std::printf("%-8d %-7s %10.3f %9s\n", p, preview ? "on" : "off", s.seconds,
                  preview ? std::to_string(s.previews).c_str() : "-");
      std::fflush(stdout);
    }
    withPreview.push_back(a), without.push_back(b), ratios.push_back(a / b);
  }
  const double medOn = bench::median(withPreview), medOff = bench::median(without), medRatio = bench::median(ratios);
  std::printf("\nmedian task: %.3f s with previews, %.3f s without; median ratio of the pairs %.4f (%+.2f %%), pairs %.3f..%.3f\n",
              medOn, medOff, medRatio, 100 * (medRatio - 1), *std::min_element(ratios.begin(), ratios.end()),
              *std::max_element(ratios.begin(), ratios.end()));

  // The preview's own work on the job's real frames (its video, decoded).
  std::vector<farm::ImageRGB8> real;
  {
    const std::string id = on.submit(xml, {"--chunk", "100000"});
    if (on.client({"watch", id}, "alice", 1200).exitCode != 0) throw std::runtime_error("the frames' job failed");
    farm::VideoFrameReader reader((on.jobFolder(id) / "preview-bench.mkv").string());
    farm::ImageRGB8 f;
    while (reader.next(f) && real.size() < 40) real.push_back(f);
  }
  const int n = int(real.size());
  std::vector<farm::ImageRGB8> small(real.size());
  const double shrinkMs = millisecondsEach(n, [&](int i) { small[size_t(i)] = farm::previewOf(real[size_t(i)]); });
  double bytes = 0;
  const double pngMs = millisecondsEach(n, [&](int i) { bytes += double(farm::encodePng(small[size_t(i)]).size()); });
  const double perFrameMs = 1e3 * medOn / frames;
  std::printf("\nper preview (%d real frames %dx%d -> %dx%d): shrink %.2f ms on rank 0's main thread, PNG %.2f ms on "
              "its reporter thread, %.1f kB on the wire\n",
              n, w, h, small.front().width, small.front().height, shrinkMs, pngMs, bytes / n / 1e3);
  std::printf("the job's frames take %.1f ms each (median task / frames): at most one preview a second costs rank 0's "
              "main thread %.3f %% of the job, and %.3f %% of one core in all\n",
              perFrameMs, 100 * shrinkMs / 1e3, 100 * (shrinkMs + pngMs) / 1e3);
  std::printf("previews sent per job: %d..%d over %.1f s\n", *std::min_element(previews.begin(), previews.end()),
              *std::max_element(previews.begin(), previews.end()), medOn);
  std::printf("load average after: %s\n", bench::loadAverage().c_str());
  return 0;
}
