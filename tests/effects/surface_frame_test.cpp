// Surfaces as the ray caster will composite them, without the volume: the
// Taylor-Green vortex's isosurface, a mesh and the outline, shaded by the
// headlight and a scene light. Two renderers that each hold half the volume
// (plus the ghost layer) and trace their own segment of every ray give, after
// sort-last compositing, the image of one renderer. Writes the frames to look at.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "farm/image/image_io.h"
#include "farm/isosurface/isosurface.h"
#include "farm/isosurface/scene_surfaces.h"
#include "farm/render/camera.h"
#include "farm/shading/blinn_phong.h"
#include "farm/volume/generators.h"

using namespace farm;
namespace fs = std::filesystem;

namespace {

// Front-to-back "over" of the hits in [t0, t1) of every pixel's ray, shaded.
template <class Light>
PartialImage renderSurfaces(const SurfaceScene& scene, const Camera& cam, const Light& light,
                            const std::function<std::pair<float, float>(const Ray&)>& segment, MarchCounters& st) {
  PartialImage img = PartialImage::full(cam.width(), cam.height());
  const BlinnPhong material;
  std::vector<SurfaceHit> hits;
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      const Ray ray = cam.ray(x, y);
      const auto [t0, t1] = segment(ray);
      scene.intersect(ray, t0, t1, hits, st);
      double r = 0, g = 0, b = 0, T = 1;
      for (const SurfaceHit& h : hits) {
        const Color c = material.shade(h.color, h.normal, ray.direction, light);
        r += T * c.r * h.opacity;
        g += T * c.g * h.opacity;
        b += T * c.b * h.opacity;
        T -= T * h.opacity;
      }
      img.at(x, y) = {float(r), float(g), float(b), float(1 - T)};
    }
  return img;
}

fs::path outputDir() {
  const fs::path d = fs::path(VOLFARM_BINARY_DIR) / "tests" / "effects" / "surfaces";
  fs::create_directories(d);
  return d;
}

// A translucent plate across the volume at a fifth of its height, in unit coordinates.
std::string plateFile() {
  // Written aside and renamed: the tests of this file run in parallel
  // processes, and one must never read the file while another rewrites it.
  const fs::path p = outputDir() / "plate.obj";
  const fs::path tmp = outputDir() / ("plate.obj." + std::to_string(getpid()));
  std::ofstream(tmp) << "v 0.1 0.1 0.2\nv 0.9 0.1 0.2\nv 0.9 0.9 0.2\nv 0.1 0.9 0.2\nf 1 2 3 4\n";
  fs::rename(tmp, p);
  return p.string();
}

SceneSpec vortexScene() {
  SceneSpec s;
  s.isosurfaces.push_back({1.1, false, {0.95f, 0.55f, 0.2f}, 1, 1});
  s.isosurfaces.push_back({0.5, false, {0.3f, 0.6f, 1}, 0.35f, 2});
  s.meshes.push_back({"plate.obj", plateFile(), {0.9f, 0.9f, 0.9f}, 0.5f, SceneCoordinates::Unit, 3});
  s.outline = OutlineSpec{};
  return s;
}

}  // namespace

TEST(SurfaceFrame, TwoRenderersWithTheirSegmentsEqualOne) {
  auto source = makeTaylorGreen(48, 1);
  const VolumeInfo& info = source->info();
  const SceneSpec spec = vortexScene();
  const Camera cam({30, 60, 1}, info.worldBounds(), 160, 120);
  const float inf = std::numeric_limits<float>::infinity();
  MarchCounters st;

  SceneSurfaces whole(spec, info);
  const auto all = whole.forStep(0, *source->loadAll(0));
  const PartialImage reference = renderSurfaces(*all, cam, Headlight{}, [&](const Ray&) { return std::pair{0.0f, inf}; }, st);

  // Renderer A owns index x < 24, B the rest: each its voxels plus the ghost layer, each its side of the plane.
  const int cut = 24, g = kIsosurfaceGhostVoxels;
  const IndexToWorld w = IndexToWorld::of(info);
  const float cutWorld = w.point({float(cut), 0, 0}).x;
  const Bounds3i loadA{{0, 0, 0}, {cut + g, 48, 48}}, loadB{{cut - g, 0, 0}, {48, 48, 48}};
  SceneSurfaces a(spec, info, Bounds3f{{-inf, -inf, -inf}, {cutWorld, inf, inf}});
  SceneSurfaces b(spec, info, Bounds3f{{cutWorld, -inf, -inf}, {inf, inf, inf}});
  const auto sa = a.forStep(0, *source->load(0, loadA)), sb = b.forStep(0, *source->load(0, loadB));
  EXPECT_LT(sa->primitives(), all->primitives());
  EXPECT_LT(sb->primitives(), all->primitives());
  // Segments cut where the ray crosses the plane, computed alike by both.
  auto crossing = [&](const Ray& r) { return r.direction.x != 0 ? (cutWorld - r.origin.x) / r.direction.x : inf; };
  auto segmentOf = [&](bool isA) {
    return [&, isA](const Ray& r) {
      const float tc = std::max(0.0f, crossing(r));
      const bool aFirst = r.origin.x < cutWorld;  // the eye's side comes first
      return isA == aFirst ? std::pair{0.0f, tc} : std::pair{tc, inf};
    };
  };
  PartialImage ia = renderSurfaces(*sa, cam, Headlight{}, segmentOf(true), st);
  const PartialImage ib = renderSurfaces(*sb, cam, Headlight{}, segmentOf(false), st);
  // The eye is on A's side (azimuth 30: +x) or B's: composite the near one over the far one.
  const bool eyeOnA = cam.eye().x < cutWorld;
  PartialImage composite = eyeOnA ? ia : ib;
  composite.compositeOver(eyeOnA ? ib : ia);
  EXPECT_LT(maxAbsDifference(composite, reference), 1e-6f);
  EXPECT_GT(reference.occupiedRect().area(), 160 * 120 / 3);
  EXPECT_GT(st.surfaceHits, 10000u);
}

TEST(SurfaceFrame, WritesFramesToLookAt) {
  auto source = makeTaylorGreen(64, 1);
  const VolumeInfo& info = source->info();
  SceneSpec spec = vortexScene();
  const float inf = std::numeric_limits<float>::infinity();
  auto whole = [&](const Ray&) { return std::pair{0.0f, inf}; };
  MarchCounters st;
  {
    SceneSurfaces s(spec, info);
    const auto scene = s.forStep(0, *source->loadAll(0));
    const Camera cam({30, 60, 1}, info.worldBounds(), 480, 360);
    writePng((outputDir() / "vortex_headlight.png").string(),
             toRGB8(renderSurfaces(*scene, cam, Headlight{}, whole, st), {0.08f, 0.08f, 0.1f}));
    LightSpec light;
    light.kind = LightKind::Scene;
    light.direction = normalize(Vec3f{0.2f, -1, -0.6f});  // from the upper left of the picture
    writePng((outputDir() / "vortex_scene_light.png").string(),
             toRGB8(renderSurfaces(*scene, cam, directionalLightOf(light), whole, st), {0.08f, 0.08f, 0.1f}));
  }
  // Clipped: keep x >= the middle (world 0); the outline stays whole.
  spec.clipPlanes.push_back({{0, 0, 0}, {1, 0, 0}, SceneCoordinates::World, 4});
  spec.cutAways.push_back({{0.5f, 0.5f, 0.5f}, {1.1f, 1.1f, 1.1f}, SceneCoordinates::Unit, 5});
  SceneSurfaces s(spec, info);
  const auto scene = s.forStep(0, *source->loadAll(0));
  const Camera cam({30, 60, 1}, info.worldBounds(), 480, 360);
  writePng((outputDir() / "vortex_clipped.png").string(),
           toRGB8(renderSurfaces(*scene, cam, Headlight{}, whole, st), {0.08f, 0.08f, 0.1f}));
  EXPECT_TRUE(fs::exists(outputDir() / "vortex_clipped.png"));
}
