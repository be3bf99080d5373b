// Video benchmark: frames per second end to end, `mpirun -np P farm-render
// job.xml -o out.mkv` as a user runs it, at 640x360 and 1280x720, on 1 rank and
// on 2 ranks frame-parallel (group size 1) and data-parallel (group size 2,
// with fixed boxes and with boxes split per view: --balance static / view).
// The job: the built-in Taylor-Green vortex (resolution 128, 4 steps, no time
// blending) on a full orbit that runs through the steps. Wall time includes
// mpirun's start (~0.5 s) and generating the volume (in "load"); the split is
// rank 0's "render statistics" block. Every rank count uses both cores: 1 rank
// with 2 threads, 2 ranks with 1 thread each.
//
//   build/.../bench/bench_video [--frames 100] [--sizes 640x360,1280x720]
#include <CLI/CLI.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_args.h"
#include "bench/bench_report.h"
#include "farm/video/video_probe.h"

namespace fs = std::filesystem;

namespace {

using Size = bench::FrameSize;
using bench::loadAverage;
using bench::parseSizes;

struct Config {
  int ranks, groupSize;
  const char* balance;  // data-parallel boxes: "view" or "static"
};

struct Result {
  bool ok = false;
  double wall = 0, load = 0, render = 0, composite = 0, encode = 0, imbalance = 0;
  int framesInFile = 0;
  std::string log;
};



// A full orbit (three arcs of 120 degrees, so none is taken the short way
// round backwards) while time runs through the 4 steps; `frames` at 25 fps.
std::string jobXml(Size size, int frames, int resolution) {
  char b[2048];
  std::snprintf(b, sizeof b, R"(<?xml version="1.0" encoding="UTF-8"?>
<job kind="video" name="bench-video">
  <dataset source="gen:taylor-green" resolution="%d" timesteps="4"/>
  <quality step="0.75"/>
  <effects time-blend="false"/>
  <transfer curves="6" sigma="0.04"/>
  <video width="%d" height="%d" fps="25" duration="%.3f" bitrate="4M" codec="h264" container="mkv"/>
  <keyframe azimuth="0" zenith="70" zoom="1.1" time="0">
    <range index="2" color="#2a6fdb" alpha="0.1"/>
    <range index="4" color="#f2c14e" alpha="0.6"/>
    <range index="5" color="#e4572e" alpha="0.9"/>
  </keyframe>
  <keyframe azimuth="120" zenith="60" zoom="1.2" time="1"/>
  <keyframe azimuth="240" zenith="80" zoom="1.2" time="2"/>
  <keyframe azimuth="0" zenith="70" zoom="1.1" time="3"/>
</job>
)",
                resolution, size.w, size.h, frames / 25.0);
  return b;
}

// "  load      12.345 s" in the statistics block.
double statistic(const std::string& log, const std::string& name) {
  const size_t at = log.find("  " + name + " ");
  return at == std::string::npos ? -1 : std::atof(log.c_str() + at + 2 + name.size());
}

Result run(const std::string& mpirun, const std::string& farmRender, const fs::path& job, const fs::path& out,
           Config c) {
  const int threads = c.ranks == 1 ? 2 : 1;  // both cores either way
  // --bind-to none: with few ranks mpirun binds each to one core, and 1 rank x 2 threads would get one.
  const std::string cmd = mpirun + " --bind-to none -np " + std::to_string(c.ranks) + " " + farmRender + " " + job.string() +
                          " -o " + out.string() + " --log-level warn --threads " + std::to_string(threads) +
                          " --group-size " + std::to_string(c.groupSize) + " --balance " + c.balance + " 2>&1";
  fs::remove(out);
  Result r;
  const auto start = std::chrono::steady_clock::now();
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) r.log += buf;
  const int status = p ? pclose(p) : -1;
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 && fs::exists(out);
  if (!r.ok) return r;
  r.load = statistic(r.log, "load");
  r.render = statistic(r.log, "render");
  r.composite = statistic(r.log, "composite");
  r.encode = statistic(r.log, "encode");
  r.imbalance = std::max(0.0, statistic(r.log, "imbalance mean"));
  const farm::VideoProbe probe = farm::probeVideo(out.string());
  if (const farm::ProbedStream* v = probe.first(farm::ProbedStream::Kind::Video)) r.framesInFile = int(v->packets);
  fs::remove(out);
  return r;
}

std::string besideMe(const std::string& relative) {
  return (fs::read_symlink("/proc/self/exe").parent_path() / relative).lexically_normal().string();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"video benchmark: end-to-end frames per second of farm-render video jobs"};
  int frames = 100, resolution = 128;
  std::string sizesText = "640x360,1280x720", mpirun = "mpirun", farmRender = besideMe("../worker/farm-render");
  app.add_option("--frames", frames, "frames per video (100 = the 4-second orbit at 25 fps)");
  app.add_option("--resolution", resolution, "taylor-green voxels per axis");
  app.add_option("--sizes", sizesText, "frame sizes, WxH,WxH");
  app.add_option("--mpirun", mpirun, "the mpirun to launch farm-render with");
  app.add_option("--farm-render", farmRender, "the farm-render program");
  CLI11_PARSE(app, argc, argv);

  // Runs as root on the CI machines and needs no other setup.
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  setenv("OMPI_MCA_rmaps_base_oversubscribe", "1", 1);
  const fs::path dir = fs::temp_directory_path() / ("volfarm-bench-video-" + std::to_string(::getpid()));
  fs::create_directories(dir);

  std::printf("bench_video: taylor-green %d^3, 4 steps, no time blend, full orbit, %d frames at 25 fps, 4 Mbit/s\n",
              resolution, frames);
  std::printf("machine: %u hardware threads (2 cores here: 1 rank x 2 threads vs 2 ranks x 1 thread)\n",
              std::thread::hardware_concurrency());
  std::printf("load average before: %s\n", loadAverage().c_str());
  std::printf("wall includes mpirun start-up and volume generation; load/render/composite/encode are rank 0's\n\n");
  std::printf("%-10s %5s %5s %-7s %6s %8s %7s %8s %8s %9s %8s %9s\n", "size", "ranks", "group", "balance", "frames",
              "wall s", "fps", "load s", "render s", "compose s", "encode s", "imbalance");
  int failures = 0;
  for (const Size& size : parseSizes(sizesText)) {
    const fs::path job = dir / ("job-" + std::to_string(size.w) + "x" + std::to_string(size.h) + ".xml");
    std::ofstream(job) << jobXml(size, frames, resolution);
    for (const Config c : {Config{1, 1, "view"}, Config{2, 1, "view"}, Config{2, 2, "static"}, Config{2, 2, "view"}}) {
      const Result r = run(mpirun, farmRender, job, dir / "out.mkv", c);
      char label[32];
      std::snprintf(label, sizeof label, "%dx%d", size.w, size.h);
      if (!r.ok) {
        ++failures;
        std::printf("%-10s %5d %5d %-7s  failed:\n%s\n", label, c.ranks, c.groupSize, c.balance, r.log.c_str());
        continue;
      }
      std::printf("%-10s %5d %5d %-7s %6d %8.2f %7.1f %8.2f %8.2f %9.2f %8.2f %9.3f\n", label, c.ranks, c.groupSize,
                  c.groupSize > 1 ? c.balance : "-", r.framesInFile, r.wall, r.framesInFile / r.wall, r.load, r.render,
                  r.composite, r.encode, r.imbalance);
      std::fflush(stdout);
    }
  }
  std::printf("\nload average after: %s\n", loadAverage().c_str());
  fs::remove_all(dir);
  return failures ? 1 : 0;
}
