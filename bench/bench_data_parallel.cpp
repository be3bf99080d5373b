// Data-parallel frames against one rank, on the 2 ranks of this mpirun:
//
//   1x2     world rank 0 alone renders with 2 threads (rank 1 sleeps)
//   2x1     both ranks render the frame together, 1 thread each, fixed boxes
//           (balance="static")
//   2x1 view  the same with boxes split per view (balance="view")
//
// The three take turns frame by frame through the same orbit (the video of
// bench_video: a full turn at zenith 60-80 degrees, 50 frames), so machine
// load hits them alike; the table gives the median frame time of each and the
// median of the per-frame ratios to 1x2. A frame is FrameRenderer::render:
// rendering, compositing, and for 2x1 the exchange of render times; one time
// step, loaded before the timed frames; no encoding.
//
//   mpirun --bind-to none -np 2 build/.../bench/bench_data_parallel [--frames 50]
//        [--sizes 512x512,1280x720] [--datasets taylor-green,marschner-lobb]
#include <CLI/CLI.hpp>
#include <mpi.h>
#include <sched.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "bench/bench_report.h"
#include "bench/bench_scenes.h"
#include "farm/animation/keyframe_path.h"
#include "farm/io/dataset_source.h"
#include "farm/job/job_parser.h"
#include "worker/groups/frame_renderer.h"

namespace {

using bench::loadAverage;
using bench::median;

// A barrier that sleeps instead of spinning, so that a rank waiting for the
// other does not take its core away.
void sleepyBarrier() {
  MPI_Request r;
  MPI_Ibarrier(MPI_COMM_WORLD, &r);
  for (int done = 0;;) {
    MPI_Test(&r, &done, MPI_STATUS_IGNORE);
    if (done) return;
    usleep(200);
  }
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

struct Series {
  std::vector<double> ms, ratio;
  double totalMs = 0;
};

}  // namespace

int main(int argc, char** argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  int me = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &me);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  CLI::App app{"data-parallel frames on 2 ranks x 1 thread against 1 rank x 2 threads"};
  int frames = 50, resolution = 128;
  std::string sizesText = "512x512,1280x720", datasetsText = "taylor-green,marschner-lobb";
  app.add_option("--frames", frames, "frames of the orbit")->capture_default_str();
  app.add_option("--resolution", resolution, "voxels per axis of the generated volume")->capture_default_str();
  app.add_option("--sizes", sizesText, "frame sizes, WxH,WxH")->capture_default_str();
  app.add_option("--datasets", datasetsText, "built-in datasets")->capture_default_str();
  std::string compositing = "auto";
  app.add_option("--compositing", compositing, "the groups' compositing strategy (auto: shared memory on one node)")
      ->capture_default_str()
      ->check(CLI::IsMember(farm::compositingByName()));
  if (const auto rc = bench::parseOrFinalize(app, argc, argv)) return *rc;
  if (ranks != 2) {
    if (me == 0) std::fprintf(stderr, "bench_data_parallel: run it on 2 ranks (mpirun --bind-to none -np 2)\n");
    MPI_Finalize();
    return 2;
  }
  cpu_set_t set;
  sched_getaffinity(0, sizeof set, &set);
  if (me == 0) {
    std::printf("bench_data_parallel: %d frames of an orbit, 1 time step, step 0.75, compositing %s; rank 0 may use %d cores%s\n",
                frames, compositing.c_str(), CPU_COUNT(&set), CPU_COUNT(&set) < 2 ? " (run mpirun with --bind-to none)" : "");
    std::printf("load average before: %s\n\n", loadAverage().c_str());
    std::printf("%-15s %-10s %9s %9s %9s %8s %8s %11s %11s %10s %10s\n", "dataset", "size", "1x2 ms", "2x1 ms",
                "view ms", "2x1/1x2", "view/1x2", "imbal 2x1", "imbal view", "comp ms", "wait ms");
  }
  tbb::task_arena two(2), one(1);
  for (const std::string& dataset : split(datasetsText))
    for (const bench::FrameSize& size : bench::parseSizes(sizesText)) {
      farm::JobSpec job = farm::parseJobString(bench::orbitJobXml("bench-data-parallel", dataset, size.w, size.h, frames, resolution), "bench.xml", ".");
      job.compositing = farm::compositingByName().at(compositing);
      farm::JobSpec fixed = job;
      fixed.balance = farm::Balance::Static;
      const auto source = farm::makeVolumeSource(job.dataset);
      const std::vector<farm::FrameParams> path = farm::interpolateFrames(job);
      std::unique_ptr<worker::FrameRenderer> alone;
      if (me == 0) alone = std::make_unique<worker::FrameRenderer>(MPI_COMM_SELF, job, source);
      worker::FrameRenderer staticGroup(MPI_COMM_WORLD, fixed, source), viewGroup(MPI_COMM_WORLD, job, source);
      auto request = [&](int f) {
        const farm::FrameParams& p = path[size_t(f)];
        return worker::FrameRequest{p.view, p.time, p.ranges, -1, size.w, size.h};
      };
      // Warm-up: every renderer loads its data and touches its buffers.
      if (me == 0) two.execute([&] { alone->render(request(0)); });
      sleepyBarrier();
      one.execute([&] { staticGroup.renderInPlace(request(0)); });
      one.execute([&] { viewGroup.renderInPlace(request(0)); });
      const farm::RenderStats s0 = staticGroup.stats(), v0 = viewGroup.stats();
      Series a, b, c;
      auto timeGroup = [&](worker::FrameRenderer& g, int f) {
        MPI_Barrier(MPI_COMM_WORLD);
        const double t0 = MPI_Wtime();
        one.execute([&] { g.renderInPlace(request(f)); });  // as the jobs do
        double t = MPI_Wtime() - t0, slowest = 0;
        MPI_Allreduce(&t, &slowest, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
        return slowest * 1e3;
      };
      for (int f = 0; f < int(path.size()); ++f) {
        double ta = 0;
        if (me == 0) {
          const double t0 = MPI_Wtime();
          two.execute([&] { alone->render(request(f)); });
          ta = (MPI_Wtime() - t0) * 1e3;
        }
        sleepyBarrier();
        MPI_Bcast(&ta, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
        const double tb = timeGroup(staticGroup, f), tc = timeGroup(viewGroup, f);
        a.ms.push_back(ta);
        b.ms.push_back(tb);
        c.ms.push_back(tc);
        b.ratio.push_back(tb / ta);
        c.ratio.push_back(tc / ta);
        a.totalMs += ta;
        b.totalMs += tb;
        c.totalMs += tc;
      }
      farm::RenderStats ds = staticGroup.stats(), dv = viewGroup.stats();
      const double n = double(path.size());
      const double imbalanceStatic = (ds.imbalanceSum - s0.imbalanceSum) / n,
                   imbalanceView = (dv.imbalanceSum - v0.imbalanceSum) / n;
      const double compMs = (dv.compositeSeconds - v0.compositeSeconds) / n * 1e3,
                   waitMs = (dv.balanceWaitSeconds - v0.balanceWaitSeconds) / n * 1e3;
      if (me == 0) {
        char label[32];
        std::snprintf(label, sizeof label, "%dx%d", size.w, size.h);
        std::printf("%-15s %-10s %9.1f %9.1f %9.1f %8.2f %8.2f %11.3f %11.3f %10.1f %10.1f\n", dataset.c_str(), label,
                    median(a.ms), median(b.ms), median(c.ms), median(b.ratio), median(c.ratio), imbalanceStatic,
                    imbalanceView, compMs, waitMs);
        std::printf("%-15s %-10s %9s %9s %9s %8.2f %8.2f   (sums: %.2f s, %.2f s, %.2f s)\n", "", "", "", "", "",
                    b.totalMs / a.totalMs, c.totalMs / a.totalMs, a.totalMs / 1e3, b.totalMs / 1e3, c.totalMs / 1e3);
        std::fflush(stdout);
      }
    }
  if (me == 0)
    std::printf("\nratios: median of per-frame ratios; second line: ratio of the summed times.\n"
                "imbal: slowest rank's render / mean (RenderStats); comp, wait: rank 0's compositing and wait for\n"
                "the slowest rank per frame, view mode\nload average after: %s\n",
                loadAverage().c_str());
  MPI_Finalize();
  return 0;
}
