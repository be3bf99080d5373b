// A samples job's per-view accuracy checks against the measured error
// (docs/benchmarks.md, "The accuracy estimate's cost"): how far each view's
// estimate lies from its measured PSNR when every view of a ring is checked,
// and when only every k-th view is (a view between two checked ones takes the
// worse of their estimates: farm::AccuracyGuard::between, what a samples job
// does with worker::kSampleCheckStride). Through the path a job takes: its
// FrameRenderer, the pilot (worker::decideQuality), the guard's checks over a
// worker::GroupPilot; measured: the view's opacity maps at the job's setting
// against the converged render of the same maps (step 1/16, pre-integrated,
// no early termination; farm/accuracy/image_error.h).
//   bench_sample_checks [--job FILE] [--timestep N] [--strides 2,3,4,6]
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "farm/accuracy/accuracy_guard.h"
#include "farm/io/dataset_source.h"
#include "farm/job/job_parser.h"
#include "farm/samples/sample_layout.h"
#include "worker/groups/frame_renderer.h"
#include "worker/jobs/job_accuracy.h"
#include "worker/jobs/samples_job.h"

namespace {

struct ViewRow {
  int ring = 0, index = 0;  // index within the ring
  float azimuth = 0, zenith = 0;
  double estimate = 0, measured = 0;
};

// The estimate of view v of a ring when every `stride`-th is checked (as the samples job does it).
double strided(const std::vector<ViewRow>& ring, int v, int stride) {
  const auto [lo, hi] = farm::checkedAround(v, int(ring.size()), stride);
  return std::min(ring[size_t(lo)].estimate, ring[size_t(hi)].estimate);
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);  // the worker's renderer is collective over a group of one here
  CLI::App app{"A samples job's per-view accuracy checks against the measured error"};
  std::string jobFile = std::string(VOLFARM_SOURCE_DIR) + "/examples/samples-taylor-green.xml";
  int timestep = -1;
  std::vector<int> strides = {2, 3, 4, 6};
  app.add_option("--job", jobFile, "a samples job");
  app.add_option("--timestep", timestep, "the time step whose views are checked (default: the job's first)");
  app.add_option("--strides", strides, "check every k-th view of a ring")->delimiter(',');
  CLI11_PARSE(app, argc, argv);

  const farm::JobSpec job = farm::parseJobFile(jobFile);
  const auto source = farm::makeVolumeSource(job.dataset);
  const farm::SampleLayout layout = farm::makeSampleLayout(job, source->timesteps());
  if (timestep < 0) timestep = layout.timesteps.front();
  std::vector<worker::FrameRequest> views;
  std::vector<ViewRow> rows;
  for (const farm::SampleRing& ring : layout.rings)
    for (int v = 0; v < ring.views(); ++v) {
      views.push_back({{ring.azimuths[size_t(v)], ring.zenith, 1.0f}, float(timestep), {}, -1, layout.width, layout.height});
      rows.push_back({ring.index, v, ring.azimuths[size_t(v)], ring.zenith});
    }
  worker::FrameRenderer renderer(MPI_COMM_WORLD, job, source);
  worker::GroupPilot pilot(renderer, job, [&](int i) { return views[size_t(i)]; }, int(views.size()), true);
  const double start = MPI_Wtime();
  // As the samples job: its pilot views spread over the set (4 with a target, else 1).
  const worker::JobQuality quality = worker::decideQuality(
      job, &pilot, MPI_COMM_WORLD, worker::spreadViews(int(views.size()), worker::pilotViewCount(job, 4)),
      int(views.size()), 1);
  const double pilotCpu = pilot.cpuSeconds();
  farm::AccuracyGuard guard(job.quality, quality.pilot);
  for (size_t i = 0; i < views.size(); ++i) rows[i].estimate = guard.check(pilot, int(i)).psnr;
  const double checksCpu = pilot.cpuSeconds() - pilotCpu;
  const farm::QualitySetting setting = guard.setting();
  for (size_t i = 0; i < views.size(); ++i) {
    const farm::PilotRender a = pilot.render(int(i), layout.width, layout.height, setting);
    const farm::PilotRender c = pilot.render(int(i), layout.width, layout.height, farm::convergedSetting());
    rows[i].measured = farm::imageError(a.image, c.image).psnr;
  }
  std::printf("job: %s, time step %d, %zu views of %dx%d, %d maps; setting %s; pilot %.2f CPU s, checks of every "
              "view %.2f CPU s (%.1f ms a view); %.0f s in all\n\n",
              jobFile.c_str(), timestep, views.size(), layout.width, layout.height, job.transfer.curves,
              farm::settingText(setting).c_str(), pilotCpu, checksCpu, 1e3 * checksCpu / double(views.size()),
              MPI_Wtime() - start);
  std::printf("| ring | zenith | view | azimuth | measured psnr dB | estimate, every view checked |");
  for (int k : strides) std::printf(" every %d-th |", k);
  std::printf("\n| --- | --- | --- | --- | --- | --- |");
  for (size_t k = 0; k < strides.size(); ++k) std::printf(" --- |");
  std::printf("\n");
  std::vector<std::vector<ViewRow>> rings;
  for (const ViewRow& r : rows) {
    if (rings.empty() || rings.back().front().ring != r.ring) rings.emplace_back();
    rings.back().push_back(r);
  }
  for (const std::vector<ViewRow>& ring : rings)
    for (const ViewRow& r : ring) {
      std::printf("| %d | %.1f | %d | %.1f | %.1f | %.1f |", r.ring, r.zenith, r.index, r.azimuth, r.measured, r.estimate);
      for (int k : strides) std::printf(" %.1f |", strided(ring, r.index, k));
      std::printf("\n");
    }
  std::printf("\n| views checked | checks | estimate - measured dB (min / mean / max) | within 2 dB | above measured + 1 dB |\n");
  std::printf("| --- | --- | --- | --- | --- |\n");
  std::vector<int> all = {1};
  all.insert(all.end(), strides.begin(), strides.end());
  for (int k : all) {
    double lo = INFINITY, hi = -INFINITY, sum = 0;
    int n = 0, within = 0, above = 0, checks = 0;
    for (const std::vector<ViewRow>& ring : rings)
      for (const ViewRow& r : ring) {
        const double d = strided(ring, r.index, k) - r.measured;
        lo = std::min(lo, d), hi = std::max(hi, d), sum += d, ++n;
        within += std::fabs(d) <= 2.0;
        above += d > 1.0;
        checks += r.index % k == 0;
      }
    std::printf("| %s | %d of %d | %+.1f / %+.1f / %+.1f | %d of %d | %d |\n",
                k == 1 ? "every view" : ("every " + std::to_string(k) + "-th").c_str(), checks, n, lo, sum / n, hi,
                within, n, above);
  }
  MPI_Finalize();
  return 0;
}
