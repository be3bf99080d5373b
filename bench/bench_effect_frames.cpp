// What each scene effect costs in a whole frame (docs/effects.md, "What the
// effects cost"): FrameRenderer::render of the job with that one effect
// declared, next to the plain render of the same job, on the built-in
// datasets at 512x512; then the same effect declared but made irrelevant
// (an isosurface at the very top of the data's range, a mesh of one voxel in
// a corner, a clip plane beside the volume, a cut-away outside it), which shows that
// declared-but-idle costs little; and undeclared costs nothing (the plain
// row's counters are all zero).
//
// Time: the effect's renderer and the plain one render the same orbit of
// views in turns, so the machine's load hits both alike; ms/frame is the
// effect's median, "x plain" the median of the per-frame ratios; the CPU
// columns are the same of the process's CPU time (run --threads 1 on a loaded
// machine: the wall stretches with the load, the CPU much less). The first
// frame of each, which loads the step and builds per-step state (isosurfaces,
// the Embree scene, the light volume), is the setup, given above the plain
// one's. Memory: the heap the effect's renderer holds (mallinfo2: Embree's and
// OpenVDB's allocations included) above what the plain renderer holds.
//
// Shadows: the light-attenuation volume is the measured choice. The shadow-ray
// column estimates what a shadow ray per shaded sample would cost instead:
// the shaded samples (gradients) times the samples each ray would take to the
// volume's face towards the light (the mean over a uniform 16^3 grid of
// points in the volume, at the job's shadow step), times the plain render's measured cost per
// sample.
//
//   mpirun --bind-to none -np 1 build/.../bench/bench_effect_frames [--resolution 128] [--size 512] [--views 8]
#include <mpi.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <malloc.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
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

using bench::cpuSeconds;
using bench::median;

struct Effect {
  const char* name;
  std::string effects;  // <effects> element
  std::string scene;    // <scene> children
  std::string overlays; // <overlays> children
  std::string quality = "";  // more <quality> attributes
};

struct Row {
  double setupMs = 0, frameMs = 0, ratio = 0, cpuMs = 0, cpuRatio = 0, memoryMB = 0;
  farm::RenderStats stats;
};

std::string jobXml(const std::string& dataset, int resolution, int size, const Effect& e) {
  std::string xml = "<job kind=\"image\" name=\"bench-effect-frames\"><dataset source=\"gen:" + dataset +
                    "\" resolution=\"" + std::to_string(resolution) +
                    "\" timesteps=\"1\"/><quality step=\"0.5\"" + e.quality + "/><transfer curves=\"6\" sigma=\"0.05\"/>" + e.effects;
  if (!e.scene.empty()) xml += "<scene>" + e.scene + "</scene>";
  if (!e.overlays.empty()) xml += "<overlays>" + e.overlays + "</overlays>";
  xml += "<image width=\"" + std::to_string(size) + "\" height=\"" + std::to_string(size) +
         "\"/><keyframe><range index=\"2\" alpha=\"0.15\"/><range index=\"4\" alpha=\"0.5\"/>"
         "<range index=\"5\" alpha=\"0.9\"/></keyframe></job>";
  return xml;
}

// Bytes the heap holds now (Embree's and OpenVDB's allocations included).
double heapMB() {
  const struct mallinfo2 m = mallinfo2();
  return double(m.uordblks + m.hblkhd) / 1e6;
}

// A frame's wall and process CPU seconds (with --threads 1, the frame's work:
// TBB runs it on the calling thread).
struct FrameTime {
  double wall = 0, cpu = 0;
};

// One renderer of a job with its overlays, frame by frame.
struct Subject {
  explicit Subject(const farm::JobSpec& j)
      : job(j), renderer(MPI_COMM_SELF, job, farm::makeVolumeSource(job.dataset)), overlays(job, renderer.info()) {}
  FrameTime frame(int i, int views) {
    worker::FrameRequest req{{360.0f * float(i) / float(views), 65.0f, 1.0f}, 0, job.keyframes.front().ranges, -1,
                             job.image.width, job.image.height};
    const auto t = std::chrono::steady_clock::now();
    const double c = cpuSeconds();
    farm::PartialImage img = renderer.render(req);
    if (overlays.any()) overlayPixels += overlays.paint(img, 0, i, req.ranges);
    return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count(), cpuSeconds() - c};
  }
  const farm::JobSpec& job;
  worker::FrameRenderer renderer;
  farm::JobOverlays overlays;
  uint64_t overlayPixels = 0;
};

// The effect's job against the plain one, frame by frame in turns, so that the
// machine's load hits both alike: the median of the per-frame ratios. The
// first frame of each (the step's load, and the effect's per-step build) is
// the setup; memory is the heap the effect's renderer holds above the plain one's.
Row measure(Subject& plain, double plainHeapMB, const farm::JobSpec& job, int views) {
  const double before = heapMB();
  Subject effect(job);
  Row row;
  row.setupMs = 1e3 * effect.frame(0, views).wall;
  std::vector<double> t, ratio, cpu, cpuRatio;
  for (int i = 0; i < views; ++i) {
    const FrameTime p = plain.frame(i, views), e = effect.frame(i, views);
    t.push_back(e.wall);
    ratio.push_back(e.wall / p.wall);
    cpu.push_back(e.cpu);
    cpuRatio.push_back(e.cpu / p.cpu);
  }
  row.frameMs = 1e3 * median(t);
  row.ratio = median(ratio);
  row.cpuMs = 1e3 * median(cpu);
  row.cpuRatio = median(cpuRatio);
  row.memoryMB = heapMB() - before - plainHeapMB;
  row.stats = effect.renderer.stats();
  row.stats.overlayPixels = effect.overlayPixels;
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

// Whether --only keeps the effect `name` (an empty list keeps every one).
bool wanted(const std::string& only, const std::string& name) {
  if (only.empty()) return true;
  std::stringstream words(only);
  std::string w;
  while (std::getline(words, w, ','))
    if (!w.empty() && name.find(w) != std::string::npos) return true;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  CLI::App app{"what each scene effect costs in a whole frame"};
  int resolution = 128, size = 512, views = 8, threads = int(tbb::info::default_concurrency());
  std::string only, datasets = "taylor-green,marschner-lobb,sphere-shells", marcher;
  app.add_option("--resolution", resolution, "voxels per axis of the built-in datasets");
  app.add_option("--size", size, "frame width and height");
  app.add_option("--views", views, "frames per row (an orbit at zenith 65)");
  app.add_option("--threads", threads, "threads")->check(CLI::Range(1, 1024));
  app.add_option("--datasets", datasets, "built-in datasets, comma-separated");
  app.add_option("--only", only, "only the effects whose names contain one of these words, comma-separated");
  app.add_option("--marcher", marcher, "the inner loop's width, as farm-render --marcher (default: the best)");
  if (const auto rc = bench::parseOrFinalize(app, argc, argv)) return *rc;
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
  std::printf("effects in a whole frame: %d^3, %dx%d, %d threads, median of %d views, load average %s\n\n", resolution,
              size, size, threads, views, bench::loadAverage().c_str());

  const std::string mesh = std::string(VOLFARM_SOURCE_DIR) + "/tests/data/meshes/cube.obj";
  const std::string light = "<light type=\"scene\" direction=\"0.3 -0.5 -1\"/>";
  const std::vector<std::pair<Effect, Effect>> effects = {
      // {declared and working, declared but idle}
      {{"plain", "", "", ""}, {"", "", "", ""}},
      // Shading as a job file asks for it (its default gradient, the channel),
      // then each other gradient by name.
      {{"phong, headlight", "<effects shading=\"phong\"/>", "", ""}, {"", "", "", ""}},
      {{"phong, headlight, central differences",
        "<effects shading=\"phong\" gradient=\"central-differences\"/>", "", ""},
       {"", "", "", ""}},
      {{"phong, headlight, trilinear gradient", "<effects shading=\"phong\" gradient=\"trilinear\"/>", "", ""},
       {"", "", "", ""}},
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
      {{"shadows (phong, scene light, central differences)",
        "<effects shading=\"phong\" gradient=\"central-differences\"/>", light + "<shadows step=\"1\"/>", ""},
       {"", "", "", ""}},
      {{"pre-integrated classification (no effect)", "", "", "", " classification=\"preintegrated\""},
       {"", "", "", ""}},
      {{"overlays (title, time label, legend)", "", "",
        "<title>Bench</title><time-label/><legend/>"},
       {"", "", "", ""}},
  };

  // The path a job takes: FrameRenderer::render, as farm-render's; "packets" is
  // the share of rays the SIMD packets marched (every effect marches in them).
  std::printf("| dataset | effect | declared | setup ms above plain | ms/frame | × plain | CPU ms/frame | × plain (CPU) | heap MB above plain | packets | "
              "gradients | surface hits | clipped | shadow samples | overlay px |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  std::stringstream list(datasets);
  std::string dataset;
  while (std::getline(list, dataset, ',')) {
    farm::JobSpec plainJob = farm::parseJobString(jobXml(dataset, resolution, size, effects.front().first), "bench.xml", "/tmp");
    plainJob.marcher = marcher;
    const double heapBefore = heapMB();
    Subject plain(plainJob);
    const double plainSetup = 1e3 * plain.frame(0, views).wall;
    const double plainHeap = heapMB() - heapBefore;
    const farm::RenderStats plainStats = plain.renderer.stats();
    for (const auto& [on, idle] : effects) {
      for (const Effect* e : {&on, &idle}) {
        if (e->name[0] == 0 || !wanted(only, e->name)) continue;
        farm::JobSpec job;
        try {
          job = farm::parseJobString(jobXml(dataset, resolution, size, *e), "bench.xml", "/tmp");
          job.marcher = marcher;
        } catch (const std::exception& ex) {
          std::printf("| %s | %s | %s | refused: %s |\n", dataset.c_str(), e->name, e == &on ? "on" : "idle", ex.what());
          continue;
        }
        const Row r = measure(plain, plainHeap, job, views);
        const farm::RenderStats& s = r.stats;
        std::printf("| %s | %s | %s | %+.0f | %.1f | %.2f | %.1f | %.2f | %+.1f | %.0f %% | %llu | %llu | %llu | %llu | %llu |\n",
                    dataset.c_str(), e->name, e == &on ? "on" : "idle", r.setupMs - plainSetup, r.frameMs, r.ratio,
                    r.cpuMs, r.cpuRatio, r.memoryMB, s.rays ? 100.0 * double(s.packetRays) / double(s.rays) : 0.0,
                    (unsigned long long)s.gradients, (unsigned long long)s.surfaceHits,
                    (unsigned long long)s.clippedSamples, (unsigned long long)s.shadowSamples,
                    (unsigned long long)s.overlayPixels);
        std::fflush(stdout);
        if (job.scene.shadows) {
          // The alternative: a shadow ray per shaded sample, at the plain render's cost per sample.
          const farm::Vec3f towards = -job.scene.light.direction;
          const double perSample = plainStats.renderSeconds / double(std::max<uint64_t>(plainStats.samples, 1));
          const double raySamples = meanShadowRaySamples(plain.renderer.info(), towards, job.scene.shadows->step);
          const double shaded = double(s.gradients) / double(views + 1);  // per frame
          const double extraMs = 1e3 * shaded * raySamples * perSample;
          std::printf("| %s | shadow rays instead (estimate) | on | - | %.1f | %.2f | - | - | - | - | - | - | - | %.0f | - |\n",
                      dataset.c_str(), r.frameMs + extraMs, (r.frameMs + extraMs) / (r.frameMs / r.ratio),
                      shaded * raySamples);
        }
      }
    }
  }
  MPI_Finalize();
  return 0;
}
