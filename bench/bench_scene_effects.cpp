// What the parts of the scene effects cost outside the ray caster's loop,
// per time step and per frame: isosurface extraction (OpenVDB), the Embree
// scene's build and memory, the surface query for every pixel's ray of a
// frame, the clip spans of every ray, and overlays painted on a frame. Also
// the same effects declared but idle (an isovalue no voxel crosses, a clip
// plane beside the volume): what a job pays for declaring them.
//
// The inner loop's share (compositing hits with samples, clipped samples,
// shadow rays) is measured where the loop is (bench_renderer).
#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "farm/isosurface/isosurface.h"
#include "farm/isosurface/scene_surfaces.h"
#include "farm/overlay/overlay_painter.h"
#include "farm/render/camera.h"
#include "farm/scene/clip_region.h"
#include "farm/transfer/transfer_function.h"
#include "farm/volume/generators.h"

using namespace farm;

namespace {

double seconds(const std::function<void()>& f) {
  const auto t = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double medianOf(int repeats, const std::function<void()>& f) {
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) t.push_back(seconds(f));
  return median(t);
}

// Every pixel's ray against the scene, whole ray, in parallel rows.
uint64_t queryFrame(const SurfaceScene& scene, const Camera& cam, MarchCounters& total) {
  tbb::combinable<MarchCounters> local;
  tbb::parallel_for(tbb::blocked_range<int>(0, cam.height()), [&](const tbb::blocked_range<int>& rows) {
    std::vector<SurfaceHit> hits;
    MarchCounters& st = local.local();
    for (int y = rows.begin(); y < rows.end(); ++y)
      for (int x = 0; x < cam.width(); ++x) scene.intersect(cam.ray(x, y), 0, 1e30f, hits, st);
  });
  MarchCounters sum;
  local.combine_each([&](const MarchCounters& s) { sum += s; });
  total = sum;
  return sum.surfaceHits;
}

// The same queries in Embree packets (SurfaceScene::intersectPacket): 4x4
// blocks of pixels, 16 rays per rtcIntersect16.
uint64_t queryFramePackets(const SurfaceScene& scene, const Camera& cam, MarchCounters& total) {
  tbb::combinable<MarchCounters> local;
  tbb::parallel_for(tbb::blocked_range<int>(0, (cam.height() + 3) / 4), [&](const tbb::blocked_range<int>& rows) {
    std::vector<SurfaceHit> hits[SurfaceScene::kPacket];
    Ray rays[SurfaceScene::kPacket];
    float t0[SurfaceScene::kPacket], t1[SurfaceScene::kPacket];
    MarchCounters& st = local.local();
    for (int by = rows.begin(); by < rows.end(); ++by)
      for (int bx = 0; bx < cam.width(); bx += 4) {
        int n = 0;
        for (int y = 4 * by; y < std::min(4 * by + 4, cam.height()); ++y)
          for (int x = bx; x < std::min(bx + 4, cam.width()); ++x) rays[n] = cam.ray(x, y), t0[n] = 0, t1[n] = 1e30f, ++n;
        scene.intersectPacket(rays, t0, t1, n, hits, st);
      }
  });
  MarchCounters sum;
  local.combine_each([&](const MarchCounters& s) { sum += s; });
  total = sum;
  return sum.surfaceHits;
}

struct Case {
  const char* dataset;
  std::unique_ptr<VolumeSource> (*make)(int);
  float iso;  // data units
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cost of the scene effects outside the ray caster's loop"};
  int resolution = 256, width = 512, height = 512, repeats = 3, threads = int(tbb::info::default_concurrency());
  app.add_option("--resolution", resolution, "voxels per axis of the built-in datasets");
  app.add_option("--size", width, "frame width and height");
  app.add_option("--repeats", repeats, "runs per measurement (median)");
  app.add_option("--threads", threads, "threads")->check(CLI::Range(1, 1024));
  CLI11_PARSE(app, argc, argv);
  height = width;
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
  std::printf("scene effects outside the loop: %d^3 datasets, %dx%d frame, %d threads, median of %d\n\n", resolution,
              width, height, threads, repeats);

  const Case cases[] = {
      {"marschner-lobb", [](int n) { return makeMarschnerLobb(n); }, 0.5f},
      {"taylor-green", [](int n) { return makeTaylorGreen(n, 1); }, 1.0f},
      {"sphere-shells", [](int n) { return makeSphereShells(n, 1); }, 0.6f},
  };
  std::printf("| dataset | effect | triangles | extract s/step | Embree build s | Embree + normals MB | query ms/frame | packets of 16 ms/frame | hits/ray | calls |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const Case& c : cases) {
    const auto source = c.make(resolution);
    const VolumeInfo& info = source->info();
    const auto volume = source->loadAll(0);
    const Camera cam({30, 60, 1}, info.worldBounds(), width, height);
    const double rays = double(width) * height;
    // Extraction (per time step), then the Embree build (per step with isosurfaces,
    // once per job without), then the surface query of every pixel's ray.
    auto row = [&](const char* effect, const SceneSpec& spec) {
      std::vector<float> values;
      for (const IsosurfaceSpec& iso : spec.isosurfaces) values.push_back(isoValueOf(iso, info));
      std::vector<TriangleMesh> meshes;
      const double extract = values.empty() ? 0.0 : medianOf(repeats, [&] { meshes = extractIsosurfaces(*volume, values); });
      std::vector<Surface> surfaces;
      size_t triangles = 0;
      for (size_t i = 0; i < meshes.size(); ++i) {
        triangles += meshes[i].triangles.size();
        surfaces.push_back({std::make_shared<TriangleMesh>(meshes[i]), nullptr, spec.isosurfaces[i].color,
                            spec.isosurfaces[i].opacity, true, "iso"});
      }
      if (spec.outline)
        surfaces.push_back({nullptr, std::make_shared<TubeSet>(boxOutline(info.worldBounds(), outlineRadius(*spec.outline, info))),
                            spec.outline->color, spec.outline->opacity, false, "outline"});
      std::unique_ptr<SurfaceScene> scene;
      const double build = medianOf(repeats, [&] { scene = std::make_unique<SurfaceScene>(surfaces, SurfaceSceneOptions{}); });
      MarchCounters st;
      uint64_t hits = 0;
      // Single rays and packets in turns, so that the machine's load hits both alike.
      std::vector<double> single, packets;
      uint64_t packetHits = 0;
      MarchCounters pst;
      for (int i = 0; i < repeats; ++i) {
        single.push_back(seconds([&] { hits = queryFrame(*scene, cam, st); }));
        packets.push_back(seconds([&] { packetHits = queryFramePackets(*scene, cam, pst); }));
      }
      if (packetHits != hits || pst.surfaceCalls != st.surfaceCalls)
        std::fprintf(stderr, "bench_scene_effects: packets found %llu hits in %llu calls, single rays %llu in %llu\n",
                     (unsigned long long)packetHits, (unsigned long long)pst.surfaceCalls, (unsigned long long)hits,
                     (unsigned long long)st.surfaceCalls);
      std::printf("| %s | %s | %zu | %.3f | %.3f | %.1f | %.1f | %.1f | %.2f | %llu |\n", c.dataset, effect, triangles,
                  extract, build, scene->memoryBytes() / 1e6, median(single) * 1e3, median(packets) * 1e3,
                  double(hits) / rays, (unsigned long long)st.surfaceCalls);
      std::fflush(stdout);
    };
    SceneSpec iso;
    iso.isosurfaces.push_back({c.iso, false, {1, 1, 1}, 1, 1});
    row("isosurface, opaque", iso);
    iso.isosurfaces[0].opacity = 0.5f;
    row("isosurface, opacity 0.5", iso);
    SceneSpec outline;
    outline.outline = OutlineSpec{};
    row("outline", outline);
    SceneSpec idle;
    idle.isosurfaces.push_back({info.valueMax + 1, false, {1, 1, 1}, 1, 1});  // crosses no voxel
    row("idle: isovalue above every voxel", idle);
  }

  // Clip spans per ray (the volume and the surfaces take the same spans).
  {
    const auto source = makeMarschnerLobb(resolution);
    const VolumeInfo& info = source->info();
    const Camera cam({30, 60, 1}, info.worldBounds(), width, height);
    const IndexToWorld w = IndexToWorld::of(info);
    auto spansPerFrame = [&](const ClipRegion& clip) {
      return medianOf(repeats, [&] {
        std::vector<RaySpan> spans;
        size_t n = 0;
        for (int y = 0; y < height; ++y)
          for (int x = 0; x < width; ++x) {
            const Ray r = cam.ray(x, y);
            clip.keptSpans(w.toIndex(r.origin), r.direction / w.spacing, 0, 1e30f, spans);
            n += spans.size();
          }
        if (n == size_t(-1)) std::printf("%zu", n);  // keep the loop
      });
    };
    const float mid = float(resolution - 1) / 2;
    const ClipRegion cutting({{{1, 0, 0}, mid}}, {{{mid, mid, mid}, {float(resolution), float(resolution), float(resolution)}}});
    const ClipRegion idle({{{1, 0, 0}, -10}}, {});  // keeps x >= -10: all of the volume
    std::printf("\n| clip region | spans ms/frame (one thread) |\n| --- | --- |\n");
    std::printf("| a plane through the middle and a cut-away corner | %.2f |\n", spansPerFrame(cutting) * 1e3);
    std::printf("| idle: a plane beside the volume | %.2f |\n", spansPerFrame(idle) * 1e3);
  }

  // Overlays on a finished frame (one thread, on the rank that finishes frames).
  {
    VolumeInfo info;
    info.name = "taylor-green";
    info.valueMax = 2;
    OverlaySpec all;
    all.title = TitleOverlaySpec{"Taylor-Green vortex", OverlayPosition::UpperCenter, {0.045f, {1, 1, 1}, true}, 1};
    all.timeLabel = TimeLabelSpec{};
    all.legend = LegendSpec{};
    const GaussianTransfer tf = GaussianTransfer::withDefaultColors(6, 0.04f, 0.5f);
    std::printf("\n| frame | overlays | ms/frame | pixels painted |\n| --- | --- | --- | --- |\n");
    for (const auto& [w, h] : {std::pair{width, height}, std::pair{1920, 1080}}) {
      OverlayPainter painter(all, info);
      uint64_t px = 0;
      int frame = 0;
      PartialImage f = PartialImage::full(w, h);  // the finished frame exists already
      const double t = medianOf(repeats, [&] {
        px = painter.paint(f, {0.01 * frame, frame, [&](float x) { return tf(x); }}).pixels;
        ++frame;
      });
      std::printf("| %dx%d | title, time label, legend | %.2f | %llu |\n", w, h, t * 1e3, (unsigned long long)px);
    }
  }
  return 0;
}
