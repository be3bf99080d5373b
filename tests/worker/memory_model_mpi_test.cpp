// The memory model (worker/groups/memory_model.h) against the peaks measured:
// a FrameRenderer renders frames through a time series (one step, a series,
// a blended series, one shaded step with its gradient channel; fixed boxes
// and per-view splits) and the rise of the
// process's peak resident memory (VmHWM, reset per case) is what the model
// says the rank holds: its region's steps as the brick pool stores them,
// times the steps it keeps. Measured 1.02-1.17x the model (a working set of
// about 2 MiB per step held on top: brick weights and ranges, the loader's
// slab, render tiles), so the model plans within 20 %.
#include <gtest/gtest.h>
#include <malloc.h>
#include <mpi.h>

#include <fstream>
#include <string>

#include "farm/io/dataset_source.h"
#include "farm/job/job_parser.h"
#include "farm/volume/pool_memory.h"
#include "tests/worker/mpi_ranks.h"
#include "worker/groups/frame_renderer.h"
#include "worker/groups/memory_model.h"

using farmtest::rankOf;
using farmtest::sizeOf;

namespace {

double statusBytes(const std::string& key) {
  std::ifstream in("/proc/self/status");
  for (std::string k; in >> k;) {
    if (k == key + ":") {
      double kb = 0;
      in >> kb;
      return kb * 1024;
    }
    std::getline(in, k);
  }
  return 0;
}

farm::JobSpec jobOf(int timesteps, bool blend, const std::string& balance, bool shaded) {
  return farm::parseJobString("<job kind=\"image\"><dataset source=\"gen:taylor-green\" resolution=\"160\" timesteps=\"" +
                                  std::to_string(timesteps) + "\"/><effects time-blend=\"" + (blend ? "true" : "false") +
                                  (shaded ? "\" shading=\"phong\" gradient=\"precomputed" : "") +
                                  "\"/><compositing balance=\"" + balance +
                                  "\"/><image width=\"64\" height=\"64\"/><keyframe/></job>",
                              "memory.xml", "/tmp");
}

}  // namespace

TEST(MemoryModel, PeaksAreWhatTheModelSays) {
  // Big allocations are mapped, and freed memory goes back: a case's peak is its own.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  {  // Threads, MPI buffers and the like first: not the volume's.
    const farm::JobSpec warm = jobOf(1, false, "static", false);
    worker::FrameRenderer r(MPI_COMM_WORLD, warm, farm::makeVolumeSource(warm.dataset));
    r.render({farm::OrbitView{30, 60, 1}, 0, warm.keyframes.front().ranges, -1, 64, 64});
  }
  struct Case {
    int timesteps;
    bool blend;
    const char* balance;
    bool shaded;  // Phong with the precomputed gradient: the gradient channel beside each step's values
  };
  for (const Case c : {Case{1, false, "static", false}, Case{4, false, "static", false}, Case{4, true, "view", false},
                       Case{1, false, "static", true}}) {
    const farm::JobSpec job = jobOf(c.timesteps, c.blend, c.balance, c.shaded);
    const auto source = farm::makeVolumeSource(job.dataset);
    farm::trimPoolMemory();
    malloc_trim(0);
    MPI_Barrier(MPI_COMM_WORLD);
    std::ofstream("/proc/self/clear_refs") << "5";  // VmHWM = VmRSS now
    const double before = statusBytes("VmRSS");
    worker::FrameRenderer r(MPI_COMM_WORLD, job, source);
    // Forward through the series, then back (a blend reaches between steps).
    for (const float t : {0.0f, 0.4f, 1.0f, 1.6f, 2.0f, 2.5f, 3.0f, 2.2f, 1.5f})
      if (t <= float(c.timesteps - 1)) r.render({farm::OrbitView{30, 60, 1}, c.blend ? t : float(int(t)),
                                                 job.keyframes.front().ranges, -1, 64, 64});
    const double peak = statusBytes("VmHWM") - before;
    const int steps = worker::stepsHeld(c.blend, c.timesteps);
    EXPECT_GE(r.stepsKept(), steps);
    const int layers = worker::layersPerStep(job);
    EXPECT_EQ(layers, c.shaded ? 2 : 1);
    const double model =
        double(worker::heldVolumeBytes(r.loadRegion(), r.stepsKept() * layers) + worker::frameBufferBytes(64, 64));
    const std::string what = std::to_string(c.timesteps) + " steps" + (c.blend ? " blended" : "") +
                             (c.shaded ? " shaded (gradient channel)" : "") + ", " + c.balance +
                             ", rank " + std::to_string(rankOf()) + " of " + std::to_string(sizeOf()) + ": peak " +
                             std::to_string(peak / 1048576) + " MiB, model " + std::to_string(model / 1048576) + " MiB (" +
                             std::to_string(r.stepsKept()) + " steps kept)";
    std::printf("%s\n", what.c_str());
    EXPECT_GE(peak, 0.95 * model) << what;
    EXPECT_LE(peak, 1.25 * model) << what;
  }
}
