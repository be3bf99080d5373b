// What each scene effect costs in a whole frame (docs/effects.md, "What the
// effects cost"): FrameRenderer::render of the job with that one effect
// declared, next to the plain render of the same job, on the built-in
// datasets at 512x512; then the same effect declared but made irrelevant
// (an isosurface at a value no voxel reaches... of the data's own range, a
// clip plane beside the volume, a cut-away outside it), which shows that
// declared-but-idle costs little; and undeclared costs nothing (the plain
// row's counters are all zero).
//
// Time: median ms per frame over an orbit of views (the first frame of each
// row, which builds per-step state such as isosurfaces, the Embree scene or
// the light volume, is reported apart as "setup"). Memory: the process's
// resident memory after the row's frames, above the plain row's.
//
// Shadows: the light-attenuation volume is the measured choice. The shadow-ray
// column estimates what a shadow ray per shaded sample would cost instead:
// the shaded samples (gradients) times the samples each ray would take to the
// volume's face towards the light (the mean over the shaded samples' cells,
// at the job's shadow step), times the per-sample cost the plain phong row
// measured.
//
//   mpirun -np 1 build/.../bench/bench_effect_frames [--resolution 128] [--size 512] [--views 8]
#include <mpi.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "bench/bench_report.h"
#include "farm/io/dataset_source.h"
#include "farm/job/job_parser.h"
#include "farm/overlay/job_overlays.h"
#include "worker/groups/frame_renderer.h"

namespace {

using bench::median;

double residentMB() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / 1e6;
}

struct Effect {
  const char* name;
  std::string effects;  // <effects> element
  std::string scene;    // <scene> children
  std::string overlays; // <overlays> children
};

struct Row {
  double setupMs = 0, frameMs = 0, memoryMB = 0;
  farm::RenderStats stats;
};

std::string jobXml(const std::string& dataset, int resolution, int size, const Effect& e) {
  std::string xml = "<job kind=\"image\" name=\"bench-effect-frames\"><dataset source=\"gen:" + dataset +
                    "\" resolution=\"" + std::to_string(resolution) +
                    "\" timesteps=\"1\"/><quality step=\"0.5\"/><transfer curves=\"6\" sigma=\"0.05\"/>" + e.effects;
  if (!e.scene.empty()) xml += "<scene>" + e.scene + "</scene>";
  if (!e.overlays.empty()) xml += "<overlays>" + e.overlays + "</overlays>";
  xml += "<image width=\"" + std::to_string(size) + "\" height=\"" + std::to_string(size) +
         "\"/><keyframe><range index=\"2\" alpha=\"0.15\"/><range index=\"4\" alpha=\"0.5\"/>"
         "<range index=\"5\" alpha=\"0.9\"/></keyframe></job>";
  return xml;
}

Row measure(const farm::JobSpec& job, int views) {
  auto source = farm::makeVolumeSource(job.dataset);
  worker::FrameRenderer renderer(MPI_COMM_SELF, job, source);
  farm::JobOverlays overlays(job, renderer.info());
  Row row;
  farm::RenderStats painted;
  auto frame = [&](int i) {
    worker::FrameRequest req{{360.0f * float(i) / float(views), 65.0f, 1.0f}, 0, job.keyframes.front().ranges, -1,
                             job.image.width, job.image.height};
    const auto t = std::chrono::steady_clock::now();
    farm::PartialImage img = renderer.render(req);
    if (overlays.any()) painted.overlayPixels += overlays.paint(img, 0, i, req.ranges);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  // The step is loaded before the first frame: loading is not a frame's cost.
  row.setupMs = 1e3 * frame(0);
  std::vector<double> t;
  for (int i = 0; i < views; ++i) t.push_back(frame(i));
  row.frameMs = 1e3 * median(t);
  row.memoryMB = residentMB();
  row.stats = renderer.stats();
  row.stats.overlayPixels = painted.overlayPixels;
  return row;
}

// The mean number of samples from a point of the volume to its face towards
// the light, at `step` voxels, over a grid of points (the shaded samples are
// spread through the volume; this is their expected shadow-ray length).
double meanShadowRaySamples(const farm::VolumeInfo& info, farm::Vec3f towards, float step) {
  const farm::Vec3f d = farm::normalize(towards);
  double sum = 0;
  int n = 0;
  const int g = 16;
  for (int k = 0; k < g; ++k)
    for (int j = 0; j < g; ++j)
      for (int i = 0; i < g; ++i) {
        const farm::Vec3f p{(float(i) + 0.5f) / g * float(info.dims.x), (float(j) + 0.5f) / g * float(info.dims.y),
                            (float(k) + 0.5f) / g * float(info.dims.z)};
        float tmax = 1e30f;
        for (int a = 0; a < 3; ++a) {
          if (d[a] > 1e-6f) tmax = std::min(tmax, (float(info.dims[a]) - p[a]) / d[a]);
          if (d[a] < -1e-6f) tmax = std::min(tmax, -p[a] / d[a]);
        }
        sum += tmax / step;
        ++n;
      }
  return sum / n;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  CLI::App app{"what each scene effect costs in a whole frame"};
  int resolution = 128, size = 512, views = 8, threads = int(tbb::info::default_concurrency());
  std::string datasets = "taylor-green,marschner-lobb,sphere-shells";
  app.add_option("--resolution", resolution, "voxels per axis of the built-in datasets");
  app.add_option("--size", size, "frame width and height");
  app.add_option("--views", views, "frames per row (an orbit at zenith 65)");
  app.add_option("--threads", threads, "threads")->check(CLI::Range(1, 1024));
  app.add_option("--datasets", datasets, "built-in datasets, comma-separated");
  if (const auto rc = bench::parseOrFinalize(app, argc, argv)) return *rc;
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
  std::printf("effects in a whole frame: %d^3, %dx%d, %d threads, median of %d views, load average %s\n\n", resolution,
              size, size, threads, views, bench::loadAverage().c_str());

  const std::string mesh = std::string(VOLFARM_SOURCE_DIR) + "/tests/data/meshes/cube.obj";
  const std::string light = "<light type=\"scene\" direction=\"0.3 -0.5 -1\"/>";
  const std::vector<std::pair<Effect, Effect>> effects = {
      // {declared and working, declared but idle}
      {{"plain", "", "", ""}, {"", "", "", ""}},
      {{"phong, headlight", "<effects shading=\"phong\"/>", "", ""}, {"", "", "", ""}},
      {{"phong, scene light", "<effects shading=\"phong\"/>", light, ""}, {"", "", "", ""}},
      {{"isosurface, opaque", "", "<isosurface value=\"0.55\" normalized=\"true\"/>", ""},
       {"isosurface at the range's top", "", "<isosurface value=\"0.99999\" normalized=\"true\"/>", ""}},
      {{"isosurface, opacity 0.4", "", "<isosurface value=\"0.55\" normalized=\"true\" opacity=\"0.4\"/>", ""}, {"", "", "", ""}},
      {{"mesh (OBJ cube, opacity 0.5)", "",
        "<mesh path=\"" + mesh + "\" coordinates=\"unit\" opacity=\"0.5\"/>", ""},
       {"mesh of one voxel in a corner", "", "<mesh path=\"" + mesh + "\" coordinates=\"index\" opacity=\"0.5\"/>", ""}},
      {{"outline", "", "<outline/>", ""}, {"", "", "", ""}},
      {{"clip plane through the middle", "",
        "<clip-plane origin=\"0.5 0.5 0.5\" normal=\"1 0.2 0\" coordinates=\"unit\"/>", ""},
       {"clip plane beside the volume", "",
        "<clip-plane origin=\"-1 0.5 0.5\" normal=\"1 0 0\" coordinates=\"unit\"/>", ""}},
      {{"cut-away corner", "", "<cut-away min=\"0.5 0.5 0.5\" max=\"1.2 1.2 1.2\" coordinates=\"unit\"/>", ""},
       {"cut-away outside the volume", "",
        "<cut-away min=\"2 2 2\" max=\"3 3 3\" coordinates=\"unit\"/>", ""}},
      {{"shadows (phong, scene light)", "<effects shading=\"phong\"/>", light + "<shadows step=\"1\"/>", ""},
       {"", "", "", ""}},
      {{"overlays (title, time label, legend)", "", "",
        "<title>Bench</title><time-label/><legend/>"},
       {"", "", "", ""}},
  };

  std::printf("| dataset | effect | declared | setup ms | ms/frame | × plain | MB above plain | gradients | surface hits | "
              "clipped | shadow samples | overlay px |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  std::stringstream list(datasets);
  std::string dataset;
  while (std::getline(list, dataset, ',')) {
    Row plain, phong;
    for (const auto& [on, idle] : effects) {
      for (const Effect* e : {&on, &idle}) {
        if (e->name[0] == 0) continue;
        farm::JobSpec job;
        try {
          job = farm::parseJobString(jobXml(dataset, resolution, size, *e), "bench.xml", "/tmp");
        } catch (const std::exception& ex) {
          std::printf("| %s | %s | %s | refused: %s |\n", dataset.c_str(), e->name, e == &on ? "on" : "idle", ex.what());
          continue;
        }
        const Row r = measure(job, views);
        if (e == &on && std::string(e->name) == "plain") plain = r;
        if (e == &on && std::string(e->name) == "phong, headlight") phong = r;
        const farm::RenderStats& s = r.stats;
        std::printf("| %s | %s | %s | %.1f | %.1f | %.2f | %+.1f | %llu | %llu | %llu | %llu | %llu |\n", dataset.c_str(),
                    e->name, e == &on ? "on" : "idle", r.setupMs, r.frameMs, r.frameMs / plain.frameMs,
                    r.memoryMB - plain.memoryMB, (unsigned long long)s.gradients, (unsigned long long)s.surfaceHits,
                    (unsigned long long)s.clippedSamples, (unsigned long long)s.shadowSamples,
                    (unsigned long long)s.overlayPixels);
        std::fflush(stdout);
        if (job.scene.shadows && phong.stats.samples > 0) {
          // The alternative: a shadow ray per shaded sample, at the per-sample cost of the phong row.
          const auto source = farm::makeVolumeSource(job.dataset);
          const farm::Vec3f towards = -job.scene.light.direction;
          const double perSample = phong.stats.renderSeconds / double(phong.stats.samples);
          const double raySamples = meanShadowRaySamples(source->info(), towards, job.scene.shadows->step);
          const double frames = double(views + 1);
          const double estimate = double(s.gradients) / frames * raySamples * perSample;
          std::printf("| %s | shadow rays instead (estimate) | on | - | %.1f | %.2f | - | - | - | - | %.0f | - |\n",
                      dataset.c_str(), phong.frameMs + 1e3 * estimate, (phong.frameMs + 1e3 * estimate) / plain.frameMs,
                      double(s.gradients) / frames * raySamples);
        }
      }
    }
  }
  MPI_Finalize();
  return 0;
}
