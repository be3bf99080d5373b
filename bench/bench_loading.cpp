// Loading benchmark (docs/benchmarks.md, "Loading"):
//  - load: .vdb files of Marschner-Lobb n^3 (dense floats, written by farm's
//    own writeVdb) loaded into brick pools, whole and as rank 0's region of a
//    2-rank split (its box plus ghost layer). Each load runs in a fresh process
//    (`--load-once`), so its page faults and peak memory are its own: seconds,
//    voxels/s, and the peak resident memory during the load (VmHWM reset
//    before it, minus VmRSS before it; anonymous and file-backed peaks sampled)
//    against the bytes of the bricks it made.
//  - video: a time series of .vdb files (Taylor-Green steps) rendered by
//    farm-render into a short video, with and without prefetch: wall time,
//    rank 0's load, render and hidden-load seconds.
// With --baseline BIN (this program built at an older commit) and
// --baseline-farm-render, the old code runs in the same run, alternating with
// the new, so the ratios come from one run on the same machine load.
//
//   build/.../bench/bench_loading [--sizes 256,512] [--repeats 3] [--threads 1,2]
//       [--baseline OLD/bench_loading] [--baseline-farm-render OLD/farm-render]
//       [--video-steps 20 --video-resolution 192 --video-frames 40] [--no-video]
//       [--video-layouts 1x2,1x1,2x1]
// A video layout RxT is R ranks of T render threads each. Where R x T leaves a
// core free (1x1 on 2 cores), prefetch loads there, beside the render; where
// the render takes every core, the loads share them.
#include <CLI/CLI.hpp>
#include <sys/resource.h>
#include <sys/wait.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "farm/io/dataset_source.h"
#include "farm/io/vdb_file.h"
#include "farm/render/raycaster.h"
#include "farm/volume/generators.h"
#include "worker/decomposition/decomposition.h"

namespace fs = std::filesystem;

namespace {

constexpr double kMiB = 1024.0 * 1024.0;

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

// Fields of /proc/self/status in bytes.
std::map<std::string, uint64_t> status(std::initializer_list<const char*> keys) {
  std::map<std::string, uint64_t> out;
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    for (const char* k : keys) {
      const std::string prefix = std::string(k) + ":";
      if (line.rfind(prefix, 0) == 0) out[k] = uint64_t(std::stoull(line.substr(prefix.size()))) * 1024;
    }
  return out;
}

// User + system seconds of this process (the sampler thread's share is small).
double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string run(const std::string& cmd, int* exitCode) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int st = p ? pclose(p) : -1;
  *exitCode = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

// "key=value" from a result line.
double field(const std::string& line, const std::string& key) {
  const size_t at = line.find(" " + key + "=");
  return at == std::string::npos ? -1 : std::atof(line.c_str() + at + key.size() + 2);
}

// ---- one load in this process ------------------------------------------------

// "gen:N": the built-in Marschner-Lobb generator at N^3, else a .vdb file.
std::shared_ptr<const farm::VolumeSource> sourceOf(const std::string& what) {
  if (what.rfind("gen:", 0) == 0) return farm::makeMarschnerLobb(std::atoi(what.c_str() + 4));
  farm::DatasetSpec d;
  d.source = farm::DatasetSource::Vdb;
  d.files = {what};
  return farm::makeVolumeSource(d);
}

int loadOnce(const std::string& what, const std::string& regionKind, int threads, bool warm) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(std::max(threads, 1)));
  const auto source = sourceOf(what);
  const farm::VolumeInfo info = source->info();
  farm::Bounds3i region = info.voxelBounds();
  if (regionKind == "half") {
    // The region rank 0 of a 2-rank group loads, as FrameRenderer computes it.
    const worker::Decomposition dec = worker::Decomposition::build(info.brickGrid(), source->brickWeights(), 2);
    region = worker::voxelRegion(dec.box(0), info, farm::ghostVoxels(farm::RenderSettings{}));
  }
  // A time series loads step after step: warm, the previous step's memory is
  // free for this one (loaded and dropped before the timed load). The peak
  // counts from before that first load, so memory kept for reuse counts too.
  const uint64_t baseRss = status({"VmRSS"}).at("VmRSS");
  if (warm) source->load(0, region);
  // Samples anonymous and file-backed resident memory while the load runs.
  std::atomic<bool> done{false};
  uint64_t anonPeak = 0, filePeak = 0;
  std::thread sampler([&] {
    while (!done.load()) {
      const auto s = status({"RssAnon", "RssFile"});
      anonPeak = std::max(anonPeak, s.count("RssAnon") ? s.at("RssAnon") : 0);
      filePeak = std::max(filePeak, s.count("RssFile") ? s.at("RssFile") : 0);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  std::ofstream("/proc/self/clear_refs") << "5";  // resets VmHWM to the current VmRSS
  const auto before = status({"VmRSS", "RssAnon", "RssFile"});
  const double cpu0 = cpuSeconds();
  const auto start = std::chrono::steady_clock::now();
  const auto volume = source->load(0, region);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double cpu = cpuSeconds() - cpu0;
  const auto after = status({"VmHWM"});
  done = true;
  sampler.join();
  std::printf("RESULT seconds=%.6f cpu=%.6f voxels=%llu hwm=%llu anon=%llu file=%llu bricks=%llu stored=%llu\n", seconds,
              cpu, (unsigned long long)region.intersect(info.voxelBounds()).volume(),
              (unsigned long long)(after.at("VmHWM") - std::min(baseRss, before.at("VmRSS"))),
              (unsigned long long)(anonPeak > before.at("RssAnon") ? anonPeak - before.at("RssAnon") : 0),
              (unsigned long long)(filePeak > before.at("RssFile") ? filePeak - before.at("RssFile") : 0),
              (unsigned long long)volume->memoryBytes(), (unsigned long long)volume->storedBricks());
  return 0;
}

// ---- data ----------------------------------------------------------------------

// Marschner-Lobb n^3 as a dense volume: every voxel active (a dense float file).
void writeMarschnerLobb(const std::string& path, int n) {
  farm::DenseVolume v;
  v.dims = {n, n, n};
  v.values.resize(size_t(n) * n * n);
  tbb::parallel_for(0, n, [&](int z) {
    const auto c = [n](int i) { return -1.0 + 2.0 * double(i) / double(n - 1); };
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) v.values[v.index(x, y, z)] = float(farm::MarschnerLobb::value(c(x), c(y), c(z)));
  });
  farm::writeVdb(path, v, -std::numeric_limits<float>::infinity(), "density");
}

void writeTaylorGreenStep(const std::string& path, int n, int step) {
  farm::DenseVolume v;
  v.dims = {n, n, n};
  v.values.resize(size_t(n) * n * n);
  const double pi2 = 2 * 3.14159265358979323846;
  tbb::parallel_for(0, n, [&](int z) {
    const auto c = [n, pi2](int i) { return pi2 * double(i) / double(n - 1); };
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        v.values[v.index(x, y, z)] =
            float(farm::TaylorGreen::value(c(x), c(y), c(z), step * farm::TaylorGreen::kStepTime));
  });
  farm::writeVdb(path, v, -std::numeric_limits<float>::infinity(), "density");
}

// ---- the load table --------------------------------------------------------------

struct LoadCase {
  std::string source, label;  // a .vdb file or "gen:N"
  std::string part;           // whole | half
  int threads;
  bool warm;
};

struct LoadRow {
  std::vector<double> seconds, cpu, hwm, anon, file;
  double voxels = 0, bricks = 0;
  bool ok = true;
  std::string error;
};

void measureLoad(const std::string& bin, const LoadCase& c, LoadRow& row) {
  int code = 0;
  const std::string out = run(bin + " --load-once " + c.source + " --region " + c.part + " --threads " +
                                  std::to_string(c.threads) + (c.warm ? " --warm" : ""),
                              &code);
  const size_t at = out.find("RESULT");
  if (code != 0 || at == std::string::npos) {
    row.ok = false;
    row.error = out;
    return;
  }
  const std::string line = " " + out.substr(at + 7, out.find('\n', at) - at - 7);
  row.seconds.push_back(field(line, "seconds"));
  row.cpu.push_back(field(line, "cpu"));
  row.hwm.push_back(field(line, "hwm"));
  row.anon.push_back(field(line, "anon"));
  row.file.push_back(field(line, "file"));
  row.voxels = field(line, "voxels");
  row.bricks = field(line, "bricks");
}

// ---- the video table --------------------------------------------------------------

struct VideoRow {
  std::vector<double> wall, load, hidden, render;
  bool ok = true;
  std::string error;
};

double statistic(const std::string& log, const std::string& name) {
  const size_t at = log.find("  " + name + " ");
  return at == std::string::npos ? -1 : std::atof(log.c_str() + at + 2 + name.size());
}

std::string videoJob(const std::string& glob, int steps, int frames) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<job kind=\"video\" name=\"bench-loading\">\n"
    << "  <dataset source=\"vdb\" path=\"" << glob << "\" timesteps=\"" << steps << "\"/>\n"
    << "  <quality step=\"1\"/>\n"
    << "  <transfer curves=\"6\" sigma=\"0.05\"/>\n"
    << "  <video width=\"640\" height=\"360\" fps=\"25\" duration=\"" << frames / 25.0
    << "\" bitrate=\"4M\" codec=\"h264\" container=\"mkv\"/>\n"
    << "  <keyframe azimuth=\"0\" zenith=\"70\" zoom=\"1.1\" time=\"0\">\n"
    << "    <range index=\"2\" color=\"#2a6fdb\" alpha=\"0.1\"/>\n"
    << "    <range index=\"4\" color=\"#f2c14e\" alpha=\"0.6\"/>\n"
    << "    <range index=\"5\" color=\"#e4572e\" alpha=\"0.9\"/>\n"
    << "  </keyframe>\n"
    << "  <keyframe azimuth=\"90\" zenith=\"60\" zoom=\"1.2\" time=\"" << steps - 1 << "\"/>\n"
    << "</job>\n";
  return x.str();
}

struct Layout {
  int ranks = 1, threads = 2;  // render threads per rank
};

VideoRow measureVideo(const std::string& farmRender, const std::string& extra, const fs::path& job,
                      const fs::path& out, Layout layout, VideoRow row) {
  const int ranks = layout.ranks, threads = layout.threads;
  fs::remove(out);
  int code = 0;
  const auto start = std::chrono::steady_clock::now();
  const std::string log = run("mpirun --bind-to none -np " + std::to_string(ranks) + " " + farmRender + " " +
                                  job.string() + " -o " + out.string() + " --log-level warn --threads " +
                                  std::to_string(threads) + " --group-size " + std::to_string(ranks) + extra,
                              &code);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (code != 0 || !fs::exists(out)) {
    row.ok = false;
    row.error = log;
    return row;
  }
  row.wall.push_back(wall);
  row.load.push_back(statistic(log, "load"));
  row.hidden.push_back(std::max(0.0, statistic(log, "load hidden")));
  row.render.push_back(statistic(log, "render"));
  fs::remove(out);
  return row;
}

std::string besideMe(const std::string& relative) {
  return (fs::read_symlink("/proc/self/exe").parent_path() / relative).lexically_normal().string();
}

// The non-empty items of a comma-separated list.
std::vector<std::string> commaItems(const std::string& text) {
  std::vector<std::string> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) v.push_back(item);
  return v;
}

std::vector<Layout> parseLayouts(const std::string& text) {
  std::vector<Layout> v;
  for (const std::string& item : commaItems(text)) {
    Layout l;
    char x = 0;
    std::istringstream in(item);
    if (!(in >> l.ranks >> x >> l.threads) || x != 'x' || l.ranks < 1 || l.threads < 1)
      throw std::invalid_argument("--video-layouts: '" + item + "' is not RANKSxTHREADS (e.g. 1x2)");
    v.push_back(l);
  }
  return v;
}

std::vector<int> parseInts(const std::string& text) {
  std::vector<int> v;
  for (const std::string& item : commaItems(text)) v.push_back(std::atoi(item.c_str()));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"loading benchmark: .vdb load throughput and peak memory; a time-series video with and without prefetch"};
  std::string loadOnceFile, region = "whole", sizesText = "256,512", threadsText = "1,2", genText = "512,1024";
  std::string baseline, baselineRender, layoutsText = "1x2,1x1,2x1";
  std::string dirText = (fs::temp_directory_path() / "volfarm-bench-loading").string();
  std::string farmRender = besideMe("../worker/farm-render");
  int threads = 2, repeats = 3, videoSteps = 20, videoResolution = 192, videoFrames = 40;
  bool noVideo = false, noLoad = false, warm = false;
  app.add_option("--load-once", loadOnceFile, "(internal) load this file once and print one RESULT line");
  app.add_option("--region", region, "(with --load-once) whole|half");
  app.add_option("--threads", threads, "(with --load-once) TBB threads");
  app.add_flag("--warm", warm, "(with --load-once) load once untimed first");
  app.add_option("--generator-sizes", genText, "Marschner-Lobb generator resolutions (rank 0's half)");
  app.add_option("--sizes", sizesText, "Marschner-Lobb resolutions of the load table");
  app.add_option("--thread-counts", threadsText, "threads of the load table");
  app.add_option("--repeats", repeats, "repeats per row (medians are printed)");
  app.add_option("--dir", dirText, "where the .vdb files are made (kept for the next run)");
  app.add_option("--baseline", baseline, "bench_loading built at an older commit: its loads as the 'before' column");
  app.add_option("--baseline-farm-render", baselineRender, "farm-render built at an older commit for the video table");
  app.add_option("--farm-render", farmRender, "the farm-render program");
  app.add_option("--video-steps", videoSteps, "time steps of the video's series");
  app.add_option("--video-resolution", videoResolution, "voxels per axis of each step");
  app.add_option("--video-frames", videoFrames, "frames of the video (25 fps)");
  app.add_option("--video-layouts", layoutsText, "RANKSxTHREADS of the video table, comma-separated");
  app.add_flag("--no-video", noVideo, "skip the video table");
  app.add_flag("--no-load", noLoad, "skip the load table");
  CLI11_PARSE(app, argc, argv);
  std::vector<Layout> layouts;
  try {
    layouts = parseLayouts(layoutsText);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "bench_loading: %s\n", e.what());
    return 2;
  }
  if (!loadOnceFile.empty()) return loadOnce(loadOnceFile, region, threads, warm);

  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  setenv("OMPI_MCA_rmaps_base_oversubscribe", "1", 1);
  const fs::path dir(dirText);
  fs::create_directories(dir);
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::printf("bench_loading: %u hardware threads; load average before: %s\n", std::thread::hardware_concurrency(),
              loadAverage().c_str());
  int failures = 0;

  if (!noLoad) {
    std::printf("\nload: Marschner-Lobb n^3 into bricks, from a .vdb (dense floats, farm's writer) or the built-in\n"
                "generator (gen); 'half' = rank 0's box of a 2-rank split plus its ghost layer; cold = the first\n"
                "load of a fresh process, warm = a second load after the first was freed (a time series);\n"
                "median of %d, one process per load; peak = VmHWM during the load minus VmRSS before it\n\n",
                repeats);
    std::printf("%-8s %-5s %3s %-4s %8s | %8s %8s %6s | %7s %7s | %7s %7s | %8s %6s %6s\n", "source", "part", "thr",
                "mode", "Mvoxels", "before s", "after s", "ratio", "before", "after", "before", "after", "bricks",
                "before", "after");
    std::printf("%-8s %-5s %3s %-4s %8s | %8s %8s %6s | %7s %7s | %7s %7s | %8s %6s %6s\n", "", "", "", "", "", "",
                "", "", "Mvox/s", "Mvox/s", "cpu s", "cpu s", "MB", "peak/b", "peak/b");
    std::vector<LoadCase> cases;
    for (const int n : parseInts(sizesText)) {
      const fs::path file = dir / ("marschner-lobb-" + std::to_string(n) + ".vdb");
      if (!fs::exists(file)) writeMarschnerLobb(file.string(), n);
      for (const char* part : {"whole", "half"})
        for (const int t : parseInts(threadsText))
          for (const bool warm : {false, true}) cases.push_back({file.string(), "vdb " + std::to_string(n), part, t, warm});
    }
    for (const int n : parseInts(genText))
      for (const int t : parseInts(threadsText)) cases.push_back({"gen:" + std::to_string(n), "gen " + std::to_string(n), "half", t, false});
    for (const LoadCase& c : cases) {
      LoadRow before, after;
      for (int r = 0; r < repeats; ++r) {
        if (!baseline.empty()) measureLoad(baseline, c, before);
        measureLoad(self, c, after);
      }
      if (!after.ok || !before.ok) {
        ++failures;
        std::printf("%-8s %-5s %3d failed:\n%s%s\n", c.label.c_str(), c.part.c_str(), c.threads, before.error.c_str(),
                    after.error.c_str());
        continue;
      }
      const double sa = median(after.seconds), sb = median(before.seconds);
      const auto peak = [&](const LoadRow& row) { return row.hwm.empty() ? 0.0 : median(row.hwm) / std::max(after.bricks, 1.0); };
      std::printf("%-8s %-5s %3d %-4s %8.1f | %8.2f %8.2f %6.1f | %7.1f %7.1f | %7.2f %7.2f | %8.0f %6.2f %6.2f\n",
                  c.label.c_str(), c.part.c_str(), c.threads, c.warm ? "warm" : "cold", after.voxels / 1e6, sb, sa,
                  sb > 0 ? sb / sa : 0.0, sb > 0 ? after.voxels / sb / 1e6 : 0.0, after.voxels / sa / 1e6,
                  median(before.cpu), median(after.cpu), after.bricks / 1e6, peak(before), peak(after));
      std::fflush(stdout);
    }
  }

  if (!noVideo) {
    const fs::path series = dir / ("taylor-green-" + std::to_string(videoResolution));
    fs::create_directories(series);
    for (int s = 0; s < videoSteps; ++s) {
      const fs::path f = series / ("step" + std::to_string(s) + ".vdb");
      if (!fs::exists(f)) writeTaylorGreenStep(f.string(), videoResolution, s);
    }
    const fs::path job = dir / "video.xml", out = dir / "video.mkv";
    std::ofstream(job) << videoJob(series.filename().string() + "/step*.vdb", videoSteps, videoFrames);
    std::printf("\nvideo: %d steps of Taylor-Green %d^3 as .vdb files, %d frames 640x360 (%.1f per step), step 1 voxel;\n"
                "median of %d; wall includes mpirun start (~0.5 s); load/render/hidden are rank 0's statistics;\n"
                "load-free = the --no-prefetch wall less its load seconds (the wall if loading cost nothing);\n"
                "wall / load-free near 1: render-bound\n\n",
                videoSteps, videoResolution, videoFrames, double(videoFrames) / videoSteps, repeats);
    std::printf("%-28s %6s %8s %8s %8s %9s %8s %10s %8s\n", "farm-render", "layout", "wall s", "load s", "render s",
                "hidden s", "hidden %", "load-free", "/ free");
    struct Variant {
      std::string label, bin, extra;
    };
    std::vector<Variant> variants;
    if (!baselineRender.empty()) variants.push_back({"before (base commit)", baselineRender, ""});
    const size_t noPrefetch = variants.size();
    variants.push_back({"after, --no-prefetch", farmRender, " --no-prefetch"});
    variants.push_back({"after, prefetch (default)", farmRender, ""});
    for (const Layout layout : layouts) {
      std::vector<VideoRow> rows(variants.size());
      for (int r = 0; r < repeats; ++r)
        for (size_t v = 0; v < variants.size(); ++v)
          rows[v] = measureVideo(variants[v].bin, variants[v].extra, job, out, layout, rows[v]);
      const double loadFree = rows[noPrefetch].ok ? median(rows[noPrefetch].wall) - median(rows[noPrefetch].load) : 0;
      const std::string name = std::to_string(layout.ranks) + "x" + std::to_string(layout.threads);
      for (size_t v = 0; v < variants.size(); ++v) {
        const VideoRow& row = rows[v];
        if (!row.ok) {
          ++failures;
          std::printf("%-28s %6s failed:\n%s\n", variants[v].label.c_str(), name.c_str(), row.error.c_str());
          continue;
        }
        const double load = median(row.load), hidden = median(row.hidden), wall = median(row.wall);
        std::printf("%-28s %6s %8.2f %8.2f %8.2f %9.2f %8.0f %10.2f %8.2f\n", variants[v].label.c_str(),
                    name.c_str(), wall, load, median(row.render), hidden, load > 0 ? 100.0 * hidden / load : 0.0,
                    loadFree, loadFree > 0 ? wall / loadFree : 0.0);
      }
      std::fflush(stdout);
    }
  }
  std::printf("\nload average after: %s\n", loadAverage().c_str());
  return failures ? 1 : 0;
}
