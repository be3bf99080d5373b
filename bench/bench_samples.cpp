// Sample-image sets on the built-in datasets: bytes per time step (all packed
// strips) and time per view, for the thesis configuration by default
// (5 x 18 views, 256^2, JPEG quality 60, 6 curves; the thesis reports about
// 500 kB per time step for one colour set). One rank, one time step.
//   bench_samples [--pole-aware] [--color] [--keep DIR]
#include <CLI/CLI.hpp>
#include <mpi.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "bench/bench_args.h"
#include "farm/samples/manifest.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/samples/sample_layout.h"
#include "farm/volume/generators.h"
#include "worker/groups/frame_renderer.h"
#include "worker/jobs/samples_job.h"

namespace {

struct Row {
  std::string dataset;
  bool poleAware = false;
  int views = 0, files = 0;
  uint64_t bytes = 0;
  double renderSeconds = 0, writeSeconds = 0, loadSeconds = 0;
};

Row runOne(farm::JobSpec job, const std::string& dir) {
  std::filesystem::create_directories(dir);
  std::shared_ptr<const farm::VolumeSource> source = farm::makeGenerator(job.dataset);
  const farm::SampleLayout layout = farm::makeSampleLayout(job, source->timesteps());
  worker::FrameRenderer renderer(MPI_COMM_SELF, job, source);
  Row row;
  row.poleAware = job.samples.poleAware;
  for (const worker::SampleTask& t : worker::sampleTasks(layout)) {
    const worker::SampleTaskResult r = worker::renderSampleTask(renderer, job, layout, t, dir);
    row.views += r.views;
    row.files += r.files;
    row.bytes += r.bytes;
    row.renderSeconds += r.renderSeconds;
    row.writeSeconds += r.writeSeconds;
  }
  row.loadSeconds = renderer.stats().loadSeconds;
  farm::writeManifest(dir, farm::makeSampleManifest(job, source->info(), layout));  // for farm-recolor
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  CLI::App app{"Sample-image set sizes and times on the built-in datasets"};
  int resolution = 128, zenith = 5, azimuth = 18, size = 256, quality = 60, curves = 6;
  bool poleAware = false, color = false;
  std::string keep;
  app.add_option("--resolution", resolution, "voxels per axis");
  app.add_option("--zenith-steps", zenith);
  app.add_option("--azimuth-steps", azimuth);
  app.add_option("--size", size, "view width and height");
  app.add_option("--quality", quality, "JPEG quality");
  app.add_option("--curves", curves);
  app.add_flag("--pole-aware", poleAware, "also run the pole-aware layout");
  app.add_flag("--color", color, "also write a colour strip set (one more JPEG per ring)");
  app.add_option("--keep", keep, "write the strips here (default: a temporary folder, removed)");
  if (const auto rc = bench::parseOrFinalize(app, argc, argv)) return *rc;
  const std::string root = keep.empty() ? (std::filesystem::temp_directory_path() / "bench_samples").string() : keep;
  const std::pair<const char*, farm::DatasetSource> datasets[] = {
      {"marschner-lobb", farm::DatasetSource::MarschnerLobb},
      {"taylor-green", farm::DatasetSource::TaylorGreen},
      {"sphere-shells", farm::DatasetSource::SphereShells}};
  std::vector<Row> rows;
  for (const auto& [name, src] : datasets)
    for (int pole = 0; pole <= (poleAware ? 1 : 0); ++pole) {
      farm::JobSpec job;
      job.kind = farm::JobKind::Samples;
      job.name = name;
      job.dataset.source = src;
      job.dataset.resolution = resolution;
      job.dataset.timesteps = 1;
      job.transfer.curves = curves;
      job.transfer.sigma = 0.04f;
      job.samples = {zenith, azimuth, size, size, quality, 0, 0, pole == 1, false};
      if (color) {
        farm::Keyframe k;
        for (int i = 0; i < curves; ++i) k.ranges.push_back({i, farm::defaultCurveColor(i, curves), i % 2 ? 0.6f : 0.2f});
        job.keyframes.push_back(k);
      }
      const std::string dir = root + "/" + name + (pole ? "-pole" : "");
      std::filesystem::remove_all(dir);
      Row row = runOne(job, dir);
      row.dataset = name;
      std::printf("%s%s done: %d views, %.1f kB\n", name, pole ? " (pole-aware)" : "", row.views, row.bytes / 1e3);
      std::fflush(stdout);
      rows.push_back(row);
    }
  std::printf("\n%d x %d views, %dx%d, JPEG quality %d (%s, 4:4:4), %d curves in %d strips per ring%s, resolution %d, 1 rank\n",
              zenith, azimuth, size, size, quality, farm::stripJpegColorTransform(), curves, farm::channelGroups(curves),
              color ? " + 1 colour strip" : "", resolution);
  std::printf("%-15s %-5s %6s %6s %14s %10s %14s %14s %9s\n", "dataset", "pole", "views", "files", "bytes/step",
              "kB/step", "ms/view render", "ms/view encode", "load s");
  for (const Row& r : rows)
    std::printf("%-15s %-5s %6d %6d %14llu %10.1f %14.1f %14.2f %9.2f\n", r.dataset.c_str(), r.poleAware ? "yes" : "no",
                r.views, r.files, (unsigned long long)r.bytes, r.bytes / 1e3, 1e3 * r.renderSeconds / r.views,
                1e3 * r.writeSeconds / r.views, r.loadSeconds);
  if (keep.empty()) std::filesystem::remove_all(root);
  MPI_Finalize();
  return 0;
}
