// Render scaling on the ranks of this mpirun (docs/compositing.md, "Render
// scaling and memory"):
//  - memory: VmHWM per rank before the volume is loaded and after one frame of
//    marschner-lobb (default resolution 256), with the rank's voxel region;
//  - data-parallel: that frame rendered by all P ranks, time split into render
//    and composite (rank 0 and the slowest rank), median of --repeat frames;
//  - groups: a --video-frames video through runVideoJob with group size 1
//    (frame-parallel) and P (data-parallel): frames per second.
// Run once per P; VmHWM is a high-water mark, so memory comes first in a fresh process.
//
//   mpirun --oversubscribe -np P build/.../bench/bench_render_scaling [--threads T]
#include <CLI/CLI.hpp>
#include <mpi.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_args.h"
#include "bench/bench_report.h"
#include "farm/io/dataset_source.h"
#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "worker/groups/frame_renderer.h"
#include "worker/jobs/video_job.h"

namespace {

using bench::median;

int worldRank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int worldSize() {
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

// A field of /proc/self/status in MiB ("VmHWM", "VmRSS").
double statusMiB(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string prefix = std::string(key) + ":";
  while (std::getline(in, line))
    if (line.rfind(prefix, 0) == 0) return std::stod(line.substr(prefix.size())) / 1024.0;  // kB
  return 0;
}

// Every rank's value, on every rank.
std::vector<double> allValues(double v) {
  std::vector<double> all(static_cast<size_t>(worldSize()));
  MPI_Allgather(&v, 1, MPI_DOUBLE, all.data(), 1, MPI_DOUBLE, MPI_COMM_WORLD);
  return all;
}
double maxOf(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
double meanOf(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / double(v.size()); }

std::string imageJob(int resolution, int w, int h, const std::string& balance) {
  return R"(<job kind="image" name="scaling">
  <compositing balance=")" + balance + R"("/>
  <dataset source="gen:marschner-lobb" resolution=")" + std::to_string(resolution) + R"("/>
  <quality step="0.5" early-termination="0.99" interpolation="trilinear"/>
  <effects shading="none"/>
  <transfer curves="6" sigma="0.04"/>
  <image width=")" + std::to_string(w) + R"(" height=")" + std::to_string(h) + R"(" format="png"/>
  <keyframe azimuth="30" zenith="60" zoom="1">
    <range index="1" color="#3060c0" alpha="0.05"/>
    <range index="3" color="#e0e0e0" alpha="0.3"/>
    <range index="5" color="#f0a030" alpha="0.8"/>
  </keyframe>
</job>)";
}

// An orbit of `frames` frames at 24 fps.
std::string videoJob(int resolution, int w, int h, int frames, const std::string& balance) {
  return R"(<job kind="video" name="scaling-video">
  <compositing balance=")" + balance + R"("/>
  <dataset source="gen:marschner-lobb" resolution=")" + std::to_string(resolution) + R"("/>
  <quality step="0.5" early-termination="0.99" interpolation="trilinear"/>
  <effects shading="none"/>
  <transfer curves="6" sigma="0.04"/>
  <video width=")" + std::to_string(w) + R"(" height=")" + std::to_string(h) + R"(" fps="24" duration=")" +
         std::to_string(frames / 24.0) + R"(" bitrate="2M" codec="h264" container="mkv"/>
  <keyframe azimuth="0" zenith="60" zoom="1"><range index="3" alpha="0.3"/><range index="5" alpha="0.8"/></keyframe>
  <keyframe azimuth="90" zenith="70" zoom="1.2"><range index="3" alpha="0.3"/><range index="5" alpha="0.8"/></keyframe>
</job>)";
}

// Starts TBB's workers now, so their stacks count in the baseline, not in the frame.
void warmUpThreads() {
  std::atomic<long> sink{0};
  tbb::parallel_for(0, 1 << 16, [&](int i) { sink += i & 1; });
}

// Memory and data-parallel timing of one image job on all ranks.
void imageSection(int resolution, int w, int h, int repeat, const std::string& balance) {
  const int me = worldRank(), P = worldSize();
  const double hwmInit = statusMiB("VmHWM");
  const farm::JobSpec job = farm::parseJobString(imageJob(resolution, w, h, balance), "scaling", ".");
  auto source = farm::makeVolumeSource(job.dataset);
  worker::FrameRenderer renderer(MPI_COMM_WORLD, job, source);
  const double hwmBefore = statusMiB("VmHWM");  // decomposition done, nothing loaded
  const farm::Keyframe& k = job.keyframes.front();
  const worker::FrameRequest req{farm::viewOf(k), k.time, k.ranges, -1, w, h};

  // Frame 0 loads the region; the high-water mark after it is the rank's peak.
  MPI_Barrier(MPI_COMM_WORLD);
  const double t0 = MPI_Wtime();
  renderer.render(req);
  const double firstFrame = MPI_Wtime() - t0;
  const double hwmAfter = statusMiB("VmHWM");
  const double loadSeconds = renderer.stats().loadSeconds;
  const double regionMiB = double(renderer.loadRegion().volume()) * sizeof(float) / (1 << 20);
  // The stored bricks (8^3 padded to 9^3): load once more, after the measurement.
  const double storedMiB = double(source->load(0, renderer.loadRegion())->memoryBytes()) / (1 << 20);

  const auto init = allValues(hwmInit), before = allValues(hwmBefore), after = allValues(hwmAfter);
  std::vector<double> net(static_cast<size_t>(P));
  for (int r = 0; r < P; ++r) net[size_t(r)] = after[size_t(r)] - before[size_t(r)];
  const auto region = allValues(regionMiB), stored = allValues(storedMiB), load = allValues(loadSeconds);
  if (me == 0) {
    std::printf("\n== memory: marschner-lobb %d^3 (float32 %.1f MiB), %dx%d, P = %d ==\n", resolution,
                std::pow(double(resolution), 3) * 4 / (1 << 20), w, h, P);
    std::printf("%4s %12s %12s %12s %12s %12s %12s %8s\n", "rank", "HWM init", "HWM before", "HWM frame", "frame-before",
                "region MiB", "bricks MiB", "load s");
    for (int r = 0; r < P; ++r)
      std::printf("%4d %12.1f %12.1f %12.1f %12.1f %12.1f %12.1f %8.2f\n", r, init[size_t(r)], before[size_t(r)],
                  after[size_t(r)], net[size_t(r)], region[size_t(r)], stored[size_t(r)], load[size_t(r)]);
    std::printf("%4s %12.1f %12.1f %12.1f %12.1f %12.1f %12.1f\n", "max", maxOf(init), maxOf(before), maxOf(after),
                maxOf(net), maxOf(region), maxOf(stored));
    std::printf("%4s %12.1f %12.1f %12.1f %12.1f %12.1f %12.1f\n", "mean", meanOf(init), meanOf(before),
                meanOf(after), meanOf(net), meanOf(region), meanOf(stored));
    std::printf("MEMORY P=%d hwm_max=%.1f hwm_mean=%.1f before_max=%.1f net_max=%.1f net_mean=%.1f region_max=%.1f "
                "bricks_max=%.1f first_frame_s=%.2f\n",
                P, maxOf(after), meanOf(after), maxOf(before), maxOf(net), meanOf(net), maxOf(region), maxOf(stored),
                firstFrame);
  }

  // Data-parallel: the same frame again, the region cached.
  // A rank's composite time includes waiting for slower renderers; frame -
  // slowest render is the compositing that no rendering hides.
  std::vector<double> wall, render0, comp0, renderMax, compMax, exposed;
  for (int i = 0; i < repeat; ++i) {
    const farm::RenderStats s0 = renderer.stats();
    MPI_Barrier(MPI_COMM_WORLD);
    const double start = MPI_Wtime();
    renderer.render(req);
    const double mine = MPI_Wtime() - start;
    const farm::RenderStats& s1 = renderer.stats();
    const auto frame = allValues(mine), rs = allValues(s1.renderSeconds - s0.renderSeconds),
               cs = allValues(s1.compositeSeconds - s0.compositeSeconds);
    wall.push_back(maxOf(frame));
    render0.push_back(rs[0]);
    comp0.push_back(cs[0]);
    renderMax.push_back(maxOf(rs));
    compMax.push_back(maxOf(cs));
    exposed.push_back(wall.back() - renderMax.back());
  }
  if (me == 0) {
    std::printf("\n== data-parallel frame: P = %d, median of %d (ms) ==\n", P, repeat);
    std::printf("%4s %10s %10s %10s %10s %10s %12s\n", "P", "frame", "render r0", "comp r0", "render max", "comp max",
                "frame-render");
    std::printf("%4d %10.1f %10.1f %10.1f %10.1f %10.1f %12.1f\n", P, 1e3 * median(wall), 1e3 * median(render0),
                1e3 * median(comp0), 1e3 * median(renderMax), 1e3 * median(compMax), 1e3 * median(exposed));
    std::printf("FRAME P=%d frame_ms=%.1f render0_ms=%.1f comp0_ms=%.1f rendermax_ms=%.1f compmax_ms=%.1f exposed_ms=%.1f\n",
                P, 1e3 * median(wall), 1e3 * median(render0), 1e3 * median(comp0), 1e3 * median(renderMax),
                1e3 * median(compMax), 1e3 * median(exposed));
  }
}

// A video job through the real video path (render groups, frame queue, encoding on rank 0).
void videoSection(int resolution, int w, int h, int frames, const std::vector<int>& groupSizes,
                  const std::string& balance) {
  const int me = worldRank(), P = worldSize();
  const farm::JobSpec job = farm::parseJobString(videoJob(resolution, w, h, frames, balance), "scaling-video", ".");
  const std::string out =
      (std::filesystem::temp_directory_path() / ("bench_render_scaling_" + std::to_string(::getpid()) + ".mkv")).string();
  std::string outName = out;  // rank 0's name, the only one that writes
  outName.resize(4096);
  MPI_Bcast(outName.data(), 4096, MPI_CHAR, 0, MPI_COMM_WORLD);
  outName = outName.c_str();
  if (me == 0) {
    std::printf("\n== video: %d frames %dx%d of marschner-lobb %d^3, P = %d ==\n", frames, w, h, resolution, P);
    std::printf("%4s %6s %7s %10s %10s %10s %10s\n", "P", "group", "groups", "seconds", "frames/s", "render s",
                "encode s");
  }
  for (int g : groupSizes) {
    if (g < 1 || g > P) continue;
    auto source = farm::makeVolumeSource(job.dataset);
    MPI_Barrier(MPI_COMM_WORLD);
    const double start = MPI_Wtime();
    const worker::VideoJobResult r = worker::runVideoJob(job, outName, source, g, {});
    MPI_Barrier(MPI_COMM_WORLD);
    const double seconds = MPI_Wtime() - start;
    const auto render = allValues(r.stats.renderSeconds);
    if (me == 0) {
      std::printf("%4d %6d %7d %10.2f %10.2f %10.2f %10.2f\n", P, g, P / g, seconds, frames / seconds, maxOf(render),
                  r.stats.encodeSeconds);
      std::printf("VIDEO P=%d group=%d seconds=%.2f fps=%.2f\n", P, g, seconds, frames / seconds);
      std::filesystem::remove(outName);
    }
  }
}

std::vector<int> parseInts(const std::string& text) {
  std::vector<int> v;
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t comma = text.find(',', pos);
    v.push_back(std::stoi(text.substr(pos, comma - pos)));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  CLI::App app{"render scaling and memory per rank on the ranks of this mpirun"};
  int threads = 0, resolution = 256, width = 512, height = 512, repeat = 5;
  int videoResolution = 128, videoWidth = 320, videoHeight = 240, videoFrames = 24;
  std::string groups, balance = "static";
  bool noImage = false, noVideo = false;
  app.add_option("--threads", threads, "render threads per rank (default: all cores)");
  app.add_option("--resolution", resolution, "marschner-lobb resolution of the memory / frame section")->capture_default_str();
  app.add_option("--width", width)->capture_default_str();
  app.add_option("--height", height)->capture_default_str();
  app.add_option("--repeat", repeat, "frames timed (median)")->capture_default_str();
  app.add_option("--video-resolution", videoResolution)->capture_default_str();
  app.add_option("--video-width", videoWidth)->capture_default_str();
  app.add_option("--video-height", videoHeight)->capture_default_str();
  app.add_option("--video-frames", videoFrames)->capture_default_str();
  app.add_option("--group-sizes", groups, "video group sizes (default: 1 and P)");
  app.add_flag("--no-image", noImage, "skip the memory and data-parallel frame section");
  app.add_option("--balance", balance,
                 "data-parallel boxes: static (each rank holds its box: the memory table) or view (split per view, "
                 "holding what the memory budget allows)")
      ->check(CLI::IsMember({"static", "view"}))
      ->capture_default_str();
  app.add_flag("--no-video", noVideo, "skip the video section");
  if (const auto rc = bench::parseOrFinalize(app, argc, argv)) return *rc;
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
  warmUpThreads();
  if (worldRank() == 0)
    std::printf("bench_render_scaling: P = %d ranks, %s threads per rank, %u hardware threads\n", worldSize(),
                threads > 0 ? std::to_string(threads).c_str() : "all", std::thread::hardware_concurrency());
  if (!noImage) imageSection(resolution, width, height, repeat, balance);
  std::vector<int> groupSizes = groups.empty() ? std::vector<int>{1, worldSize()} : parseInts(groups);
  groupSizes.erase(std::unique(groupSizes.begin(), groupSizes.end()), groupSizes.end());
  if (!noVideo) videoSection(videoResolution, videoWidth, videoHeight, videoFrames, groupSizes, balance);
  MPI_Finalize();
  return 0;
}
