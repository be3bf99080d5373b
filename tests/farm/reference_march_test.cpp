// The inner loop at every width against an independent march in double
// (farm/render/reference_march.h): the scalar reference (width 1) and the
// packets of every target this CPU runs give the double-precision image
// within float rounding, for every sampler, time blend, classification,
// shading with either light, clipping, shadows and surfaces, on the built-in
// datasets, from oblique views, along the axes and from a pole.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "farm/isosurface/scene_surfaces.h"
#include "farm/render/frame_setup.h"
#include "farm/render/raycaster_simd.h"
#include "farm/render/reference_march.h"
#include "farm/scene/clip_region.h"
#include "farm/shading/light_volume.h"
#include "farm/transfer/transfer_function.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"

using namespace farm;

namespace {

// What float positions, a float colour sum and float table interpolation
// leave of the double image: measured at most ~5e-6 per channel with
// trilinear samples. Nearest samples are discontinuous: where a sample lies
// within rounding of a half voxel, float and double positions pick
// neighbouring voxels, so views straight along an axis (every sample on a
// voxel's half) are left out for them, and the worst pixel of an oblique view
// may move by a piece's worth. The bound is on the 99.9th percentile and,
// looser, on the worst pixel.
constexpr float kTypical = 1e-4f, kWorst = 1e-3f, kWorstNearest = 5e-2f;

struct Difference {
  float worst = 0, p999 = 0;
};
Difference differenceOf(const PartialImage& a, const PartialImage& b) {
  std::vector<float> d;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const RGBA p = a.get(x, y), q = b.get(x, y);
      d.push_back(std::max({std::fabs(p.r - q.r), std::fabs(p.g - q.g), std::fabs(p.b - q.b), std::fabs(p.a - q.a)}));
    }
  std::sort(d.begin(), d.end());
  return {d.back(), d[size_t(double(d.size() - 1) * 0.999)]};
}

// Every marcher this CPU runs: the scalar reference first.
std::vector<std::string> marchers() {
  std::vector<std::string> m{"scalar"};
  for (const std::string& t : simd::targets()) m.push_back(t);
  return m;
}

// The double march shades from central differences (the other gradients are
// measured against them in gradient_test.cpp).
RenderSettings centralDifferences() {
  RenderSettings s;
  s.gradient = Gradient::CentralDifferences;
  return s;
}

struct Case {
  std::string name;
  FrameVolume volume;
  RenderSettings settings = centralDifferences();
  FrameEffects effects;
};

void expectEqualsTheDoubleMarch(const Case& c, const Camera& cam, const TransferTable& tf, Difference& seen) {
  const float worst = c.settings.interpolation == Interpolation::Nearest ? kWorstNearest : kWorst;
  const PartialImage ref = marchInDouble(c.volume, cam, tf, c.settings, c.effects);
  for (const std::string& m : marchers()) {
    SCOPED_TRACE(c.name + ", marcher " + m);
    RenderSettings s = c.settings;
    s.marcher = m;
    RenderStats st;
    const PartialImage img = render(c.volume, cam, tf, s, st, c.effects);
    const Difference d = differenceOf(img, ref);
    EXPECT_LE(d.p999, kTypical);
    EXPECT_LE(d.worst, worst);
    seen.worst = std::max(seen.worst, d.worst), seen.p999 = std::max(seen.p999, d.p999);
  }
}

const OrbitView kViews[] = {{30, 60, 1}, {0, 90, 1}, {0, 0, 1}, {17, 0.001f, 1}};

}  // namespace

TEST(ReferenceMarch, EveryWidthEqualsTheDoubleMarch) {
  const auto tg = makeTaylorGreen(24, 2);
  const BrickVolumePtr a = tg->loadAll(0), b = tg->loadAll(1);
  const auto ml = makeMarschnerLobb(28);
  const BrickVolumePtr m = ml->loadAll(0);
  const GaussianTransfer gauss = GaussianTransfer::withDefaultColors(5, 0.06f, 0.6f);
  Difference seen;
  int frames = 0;
  for (const bool pre : {false, true})
    for (const float step : {0.5f, 1.3f}) {
      TransferTable tf([&](float x) { return gauss(x); }, step);
      if (pre) tf.preIntegrate();
      for (const OrbitView& view : kViews)
        for (const Interpolation interp : {Interpolation::Trilinear, Interpolation::Nearest})
          for (const bool blend : {false, true})
            for (const Shading shading : {Shading::None, Shading::Phong}) {
              if (interp == Interpolation::Nearest && (view.zenith == 0 || view.zenith == 90)) continue;
              Case c;
              c.name = std::string(pre ? "pre-integrated" : "point") + " step " + std::to_string(step) + " view " +
                       std::to_string(view.azimuth) + "," + std::to_string(view.zenith) +
                       (interp == Interpolation::Nearest ? " nearest" : " trilinear") + (blend ? " blended" : "") +
                       (shading == Shading::Phong ? " phong" : "");
              c.volume = blend ? FrameVolume{a.get(), b.get(), 0.3f} : FrameVolume{m.get()};
              c.settings.step = step;
              c.settings.earlyTermination = 1.0f;  // no termination: a ray may stop one piece apart
              c.settings.interpolation = interp;
              c.settings.classification = pre ? Classification::PreIntegrated : Classification::Point;
              c.settings.shading = shading;
              const Camera cam = makeCamera(view, c.volume.a->info(), 23, 19);
              expectEqualsTheDoubleMarch(c, cam, tf, seen);
              ++frames;
            }
    }
  std::printf("  %d frames x %zu marchers: against the double march max |d| %g, 99.9th percentile %g\n", frames,
              marchers().size(), seen.worst, seen.p999);
}

// Pre-integration behind a large prefix: the transfer function is opaque
// over [0, 0.45], values the data never takes, so P there is about 7.5,
// and faint where the data lies. The packets take a segment's whole entries
// as a difference of prefix sums in float (marcher_model-inl.h): with float
// prefixes alone (no low parts) that difference would lose a few digits of
// each faint segment's depth, and the image would miss the double march by
// far more than the bound.
TEST(ReferenceMarch, PreIntegratedSegmentsKeepTheirDigitsBehindALargePrefix) {
  const auto vol = farmtest::volumeOf(
      24, [](int i, int j, int k) { return 0.75f + 0.2f * std::sin(0.17f * i) * std::cos(0.13f * j + 0.5f) * std::cos(0.11f * k); },
      0.0f, 1.0f);
  const auto tf = [](float x) {
    if (x < 0.45f) return ColorAlpha{{0.2f, 0.2f, 0.2f}, 1.0f};
    const float b = std::exp(-(x - 0.75f) * (x - 0.75f) / (2 * 0.08f * 0.08f));
    return ColorAlpha{{0.9f * b, 0.5f, 1.0f - 0.8f * b}, x < 0.5f ? 0.0f : 0.1f * b};
  };
  Difference seen;
  for (const float step : {0.5f, 1.3f}) {
    TransferTable table(tf, step);
    table.preIntegrate();
    for (const OrbitView& view : {OrbitView{30, 60, 1}, OrbitView{0, 90, 1}}) {
      Case c;
      c.name = "faint behind opaque, step " + std::to_string(step) + " view " + std::to_string(view.azimuth);
      c.volume = FrameVolume{vol.get()};
      c.settings.step = step;
      c.settings.earlyTermination = 1.0f;
      c.settings.classification = Classification::PreIntegrated;
      expectEqualsTheDoubleMarch(c, makeCamera(view, vol->info(), 23, 19), table, seen);
    }
  }
  std::printf("  faint behind a large prefix: against the double march max |d| %g, 99.9th percentile %g\n", seen.worst,
              seen.p999);
}

// The scene effects: a scene light with other Blinn-Phong parameters,
// shadows from its light volume, a clip plane and a cut-away, an
// isosurface (translucent and opaque) and the outline, alone and together.
TEST(ReferenceMarch, SceneEffectsEqualTheDoubleMarch) {
  const auto tg = makeTaylorGreen(32, 1);
  const BrickVolumePtr vol = tg->loadAll(0);
  const VolumeInfo& info = vol->info();
  const SceneSpec scene = farmtest::sceneLightAndClipping();
  const ClipRegion clip = ClipRegion::fromScene(scene, info);
  const GaussianTransfer gauss = GaussianTransfer::withDefaultColors(5, 0.06f, 0.5f);
  SceneSpec surfacesSpec;
  surfacesSpec.isosurfaces.push_back({0.62f, true, Color{0.9f, 0.5f, 0.2f}, 0.5f});
  surfacesSpec.isosurfaces.push_back({0.8f, true, Color{0.3f, 0.6f, 0.9f}, 1.0f});
  surfacesSpec.outline = OutlineSpec{};
  SceneSurfaces surfaces(surfacesSpec, info);
  const std::shared_ptr<const SurfaceScene> surfaceScene = surfaces.forStep(0, *vol);
  ASSERT_FALSE(surfaceScene->empty());
  Difference seen;
  for (const bool pre : {false, true}) {
    TransferTable tf([&](float x) { return gauss(x); }, 0.5);
    if (pre) tf.preIntegrate();
    const CoarseVolume coarse = coarseVolumeOf(*tg, 0, coarseFactorFor(info, 1.0f));
    const LightVolume shadows(coarse, info, tf, directionalLightOf(scene.light).towards);
    for (int effects = 1; effects < 16; ++effects)
      for (const Shading shading : {Shading::None, Shading::Phong}) {
        Case c;
        c.volume = {vol.get()};
        c.settings.earlyTermination = 1.0f;
        c.settings.classification = pre ? Classification::PreIntegrated : Classification::Point;
        c.settings.shading = shading;
        c.effects.light = scene.light;
        c.name = std::string(pre ? "pre-integrated" : "point") + (shading == Shading::Phong ? " phong" : "");
        if (effects & 1) c.effects.clip = &clip, c.name += " clipped";
        if (effects & 2) c.effects.shadows = &shadows, c.name += " shadows";
        if (effects & 4) c.effects.surfaces = surfaceScene.get(), c.name += " surfaces";
        if (effects & 8) c.effects.light = LightSpec{}, c.name += " headlight";
        for (const OrbitView& view : {OrbitView{35, 60, 1}, OrbitView{0, 0, 1}}) {
          const Camera cam = makeCamera(view, info, 27, 21);
          expectEqualsTheDoubleMarch(c, cam, tf, seen);
        }
      }
  }
  std::printf("  scene effects: against the double march max |d| %g, 99.9th percentile %g\n", seen.worst, seen.p999);
}

// Surfaces beside the volume, where no ray meets a brick: a translucent quad
// past the volume's +x face and a small opaque one behind its -y face, with
// an isosurface inside. The loop asks Embree only within the surfaces' box
// and marches only the pixels that see it or the volume; the double march
// asks along every ray. The quads must be seen outside the volume's rectangle.
TEST(ReferenceMarch, SurfacesBesideTheVolumeEqualTheDoubleMarch) {
  const auto tg = makeTaylorGreen(32, 1);
  const BrickVolumePtr vol = tg->loadAll(0);
  const VolumeInfo& info = vol->info();
  const Bounds3f box = info.worldBounds();
  const Vec3f e = box.extent();
  const auto quad = [](Vec3f o, Vec3f u, Vec3f v) {
    auto m = std::make_shared<TriangleMesh>();
    m->positions = {o, o + u, o + u + v, o + v};
    m->triangles = {{0, 1, 2}, {0, 2, 3}};
    return m;
  };
  SceneSpec isoSpec;
  isoSpec.isosurfaces.push_back({0.62f, true, Color{0.9f, 0.5f, 0.2f}, 0.5f});
  std::vector<Surface> surfaces = SceneSurfaces(isoSpec, info).forStep(0, *vol)->surfaces();
  const float x = box.hi.x + 0.4f * e.x, y = box.lo.y - 0.3f * e.y;
  surfaces.push_back({quad({x, box.lo.y, box.lo.z}, {0, e.y, 0}, {0, 0, e.z}), nullptr, Color{0.2f, 0.8f, 0.4f}, 0.5f,
                      true, "beside +x"});
  surfaces.push_back({quad({box.lo.x, y, box.lo.z}, {0.3f * e.x, 0, 0}, {0, 0, 0.3f * e.z}), nullptr,
                      Color{0.3f, 0.4f, 0.9f}, 1.0f, true, "behind -y"});
  const SurfaceScene scene(std::move(surfaces), {});
  const GaussianTransfer gauss = GaussianTransfer::withDefaultColors(5, 0.06f, 0.5f);
  const TransferTable tf([&](float v) { return gauss(v); }, 0.5);
  Difference seen;
  int outside = 0;
  for (const Shading shading : {Shading::None, Shading::Phong})
    for (const OrbitView& view : {OrbitView{35, 60, 0.5f}, OrbitView{0, 90, 0.45f}, OrbitView{180, 90, 0.45f},
                                  OrbitView{300, 120, 0.5f}}) {
      Case c;
      c.volume = {vol.get()};
      c.settings.earlyTermination = 1.0f;
      c.settings.shading = shading;
      c.effects.surfaces = &scene;
      c.name = shading == Shading::Phong ? "phong" : "unshaded";
      const Camera cam = makeCamera(view, info, 81, 65);
      expectEqualsTheDoubleMarch(c, cam, tf, seen);
      // What the quads add where the volume is not: pixels outside its rectangle.
      const Rect2i volumeRect = cam.screenRect(box);
      RenderStats st;
      const PartialImage img = render(c.volume, cam, tf, c.settings, st, c.effects);
      for (int py = 0; py < img.height(); ++py)
        for (int px = 0; px < img.width(); ++px)
          if ((px < volumeRect.x0 || px >= volumeRect.x1 || py < volumeRect.y0 || py >= volumeRect.y1) &&
              img.get(px, py).a > 0.1f)
            ++outside;
    }
  EXPECT_GT(outside, 100) << "the quads are seen beside the volume";
  std::printf("  surfaces beside the volume: against the double march max |d| %g, 99.9th percentile %g; %d pixels beside\n",
              seen.worst, seen.p999, outside);
}

// Early termination at the default threshold: the image moves by at most
// what lies behind the point where a ray stops, 1 - 0.998 (and one piece
// more where float and double stop a piece apart).
TEST(ReferenceMarch, EarlyTerminationStaysWithinItsBound) {
  const auto ml = makeMarschnerLobb(32);
  const BrickVolumePtr m = ml->loadAll(0);
  const TransferTable tf([](float x) { return GaussianTransfer::withDefaultColors(6, 0.04f, 0.9f)(x); }, 0.5);
  Case c;
  c.volume = {m.get()};
  c.settings.shading = Shading::Phong;
  const Camera cam = makeCamera({30, 60, 1}, m->info(), 31, 31);
  const PartialImage ref = marchInDouble(c.volume, cam, tf, c.settings);
  for (const std::string& mr : marchers()) {
    RenderSettings s = c.settings;
    s.marcher = mr;
    RenderStats st;
    EXPECT_LE(differenceOf(render(c.volume, cam, tf, s, st), ref).worst, 2.0f * (1.0f - s.earlyTermination)) << mr;
    EXPECT_GT(st.raysTerminatedEarly, 0u);
  }
}
