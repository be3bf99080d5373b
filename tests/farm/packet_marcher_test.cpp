// The SIMD packet marcher gives the scalar reference's images within float
// rounding, with the same counters, on every instruction set this CPU runs:
// every sampler, time blend, classification, shading (headlight and scene
// light), clipping and map model, both
// skipping modes, on the built-in datasets and a thresholded .vdb import, at
// odd image sizes (packets that do not fill a tile), views along the axes
// and from the poles, a tiny step, and for renderers owning part of the volume.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "farm/io/dataset_source.h"
#include "farm/io/vdb_file.h"
#include "farm/render/frame_setup.h"
#include "farm/render/raycaster_simd.h"
#include "farm/scene/clip_region.h"
#include "farm/transfer/transfer_function.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"
#include "tests/scratch_dir.h"

using namespace farm;

namespace {

// Float rounding: what vector expm1 (pre-integration) and the last bits of
// pow (shading) may move a channel by. Point classification without shading
// is exact (max difference 0); measured below.
constexpr float kRounding = 2e-6f;

const OrbitView kViews[] = {
    {30, 60, 1},      // oblique
    {0, 90, 1},       // straight along x
    {90, 90, 1},      // straight along y
    {0, 0, 1},        // from the north pole, straight along z
    {0, 180, 1},      // from the south pole
    {17, 0.001f, 1},  // a hair beside the pole
};

// Unshaded, then shaded from each gradient (the default first).
const std::pair<Shading, Gradient> kShadings[] = {{Shading::None, Gradient::Precomputed},
                                                  {Shading::Phong, Gradient::Precomputed},
                                                  {Shading::Phong, Gradient::CentralDifferences},
                                                  {Shading::Phong, Gradient::Trilinear}};

struct Scene {
  std::string name;
  BrickVolumePtr a, b;  // b: the next time step (time blend)
  GaussianTransfer tf;
};

std::vector<Scene> builtInScenes() {
  std::vector<Scene> scenes;
  const auto ml = makeMarschnerLobb(40);
  scenes.push_back({"marschner-lobb", ml->loadAll(0), nullptr, GaussianTransfer::withDefaultColors(6, 0.04f, 0.6f)});
  const auto tg = makeTaylorGreen(36, 2);
  scenes.push_back({"taylor-green", tg->loadAll(0), tg->loadAll(1), GaussianTransfer::withDefaultColors(5, 0.05f, 0.5f)});
  // Shells: empty space between sharp shells, most bricks transparent under the outer curves alone.
  const auto sh = makeSphereShells(44, 2);
  scenes.push_back({"sphere-shells", sh->loadAll(0), sh->loadAll(1),
                    GaussianTransfer(6, 0.03f, std::vector<Color>(6, Color{1, 0.8f, 0.5f}), {0, 0, 0, 0.9f, 0, 0.7f})});
  return scenes;
}

TransferTable tableOf(const GaussianTransfer& tf, float step, bool pre) {
  TransferTable t([&](float x) { return tf(x); }, step);
  if (pre) t.preIntegrate();
  return t;
}


// The counters that say the same pieces were taken.
void expectSameCounters(const RenderStats& ref, const RenderStats& got) {
  EXPECT_EQ(ref.rays, got.rays);
  EXPECT_EQ(ref.samples, got.samples);
  EXPECT_EQ(ref.bricksVisited, got.bricksVisited);
  EXPECT_EQ(ref.bricksSkipped, got.bricksSkipped);
  EXPECT_EQ(ref.gradients, got.gradients);
  EXPECT_EQ(ref.raysTerminatedEarly, got.raysTerminatedEarly);
  EXPECT_EQ(ref.blendedSamples, got.blendedSamples);
  EXPECT_EQ(ref.packetRays, 0u) << "the reference is scalar";
  EXPECT_EQ(got.packetRays, got.rays) << "every ray in packets";
}

// Renders with the scalar reference and with packets on every target; returns
// the largest channel difference seen.
template <class RenderFn>
float worstOverTargets(RenderSettings s, RenderFn&& render) {
  s.marcher = "scalar";
  const auto ref = render(s);
  float worst = 0;
  for (const std::string& target : simd::targets()) {
    SCOPED_TRACE("target " + target);
    s.marcher = target;
    const auto got = render(s);
    worst = std::max(worst, got.difference(ref));
    expectSameCounters(ref.stats, got.stats);
  }
  return worst;
}

struct ColourRun {
  PartialImage image;
  RenderStats stats;
  float difference(const ColourRun& o) const { return maxAbsDifference(image, o.image); }
};

struct MapsRun {
  std::vector<PartialImage> maps;
  MapLayers layers;
  RenderStats stats;
  // The depth layers of n Gaussian curves (nodes at their centres).
  static MapLayers spec(int n) {
    MapLayers l;
    for (int i = 0; i < n; ++i) l.nodes.push_back(GaussianTransfer::center(i, n));
    l.nodeScale = float(n + 1);
    l.runOpacity = 0.002;
    return l;
  }
  float difference(const MapsRun& o) const {
    float d = 0;
    for (size_t i = 0; i < maps.size(); ++i) d = std::max(d, maxAbsDifference(maps[i], o.maps[i]));
    const auto rel = [](float a, float b) { return a == b ? 0.0f : std::fabs(a - b) / std::max(1.0f, std::fabs(b)); };
    for (size_t i = 0; i < layers.pixels.size(); ++i)
      for (size_t p = 0; p < layers.pixels[i].size(); ++p) {
        // Depths in world distance, optical depths, weights: relative to at least 1.
        const MapLayer &a = layers.pixels[i][p], &b = o.layers.pixels[i][p];
        for (const auto& [x, y] : {std::pair{a.tau, b.tau}, {a.runTau, b.runTau}, {a.runDepth, b.runDepth},
                                   {a.restDepth, b.restDepth}, {a.up, b.up}, {a.down, b.down}})
          d = std::max(d, rel(x, y));
      }
    return d;
  }
};

class PacketMarcher : public ::testing::Test {
 protected:
  void SetUp() override {
    if (simd::targets().empty()) GTEST_SKIP() << "this CPU has no SIMD target (no SSE4): only the scalar path renders";
  }
};

}  // namespace

TEST_F(PacketMarcher, ColourImagesEqualTheScalarReference) {
  float worstExact = 0, worstRounded = 0;
  int renders = 0;
  for (const Scene& sc : builtInScenes())
    for (const bool pre : {false, true})
      for (const float step : {0.5f, 1.3f}) {
        const TransferTable tf = tableOf(sc.tf, step, pre);
        for (const OrbitView& view : kViews)
          for (const Interpolation interp : {Interpolation::Trilinear, Interpolation::Nearest})
            for (const bool blend : {false, true})
              for (const auto& [shading, gradient] : kShadings)
                for (const SpaceSkipping skip : {SpaceSkipping::BrickDda, SpaceSkipping::None}) {
                  if (blend && !sc.b) continue;
                  SCOPED_TRACE(testing::Message() << sc.name << (pre ? " pre-integrated" : " point") << " step "
                                                  << step << " view " << view.azimuth << "," << view.zenith
                                                  << (interp == Interpolation::Nearest ? " nearest" : " trilinear")
                                                  << (blend ? " blended" : "")
                                                  << (shading == Shading::Phong ? std::string(" phong ") + toString(gradient) : "")
                                                  << (skip == SpaceSkipping::None ? " no skipping" : ""));
                  const FrameVolume v{sc.a.get(), blend ? sc.b.get() : nullptr, 0.3f};
                  const Camera cam = makeCamera(view, sc.a->info(), 37, 23);  // odd: packets that do not fill a tile
                  RenderSettings s;
                  s.step = step;
                  s.interpolation = interp;
                  s.classification = pre ? Classification::PreIntegrated : Classification::Point;
                  s.shading = shading;
                  s.gradient = gradient;
                  s.skipping = skip;
                  s.tileSize = 8;
                  const float d = worstOverTargets(s, [&](const RenderSettings& rs) {
                    ColourRun r;
                    r.image = renderPartial(v, cam, tf, rs, {{0, 0, 0}, sc.a->brickGrid()}, r.stats);
                    return r;
                  });
                  EXPECT_LE(d, kRounding);
                  if (!pre && shading == Shading::None) worstExact = std::max(worstExact, d);
                  else worstRounded = std::max(worstRounded, d);
                  ++renders;
                }
      }
  EXPECT_EQ(worstExact, 0.0f) << "point classification without shading is bit for bit the reference";
  std::printf("  %d frames: point unshaded max |d| %g, pre-integrated or shaded max |d| %g\n", renders, worstExact,
              worstRounded);
}

TEST_F(PacketMarcher, OpacityMapsEqualTheScalarReference) {
  float worst = 0;
  for (const Scene& sc : builtInScenes())
    for (const bool pre : {false, true}) {
      std::vector<TransferTable> maps;
      for (int i = 0; i < 6; ++i) maps.push_back(tableOf(GaussianTransfer::singleCurve(6, 0.04f, i), 0.5f, pre));
      for (const OrbitView& view : kViews)
        for (const Interpolation interp : {Interpolation::Trilinear, Interpolation::Nearest})
          for (const bool blend : {false, true})
            for (const bool layers : {false, true})
              for (const SpaceSkipping skip : {SpaceSkipping::BrickDda, SpaceSkipping::None}) {
                if (blend && !sc.b) continue;
                SCOPED_TRACE(testing::Message() << sc.name << (pre ? " pre-integrated" : " point") << " view "
                                                << view.azimuth << "," << view.zenith
                                                << (interp == Interpolation::Nearest ? " nearest" : " trilinear")
                                                << (blend ? " blended" : "") << (layers ? " layers" : "")
                                                << (skip == SpaceSkipping::None ? " no skipping" : ""));
                const FrameVolume v{sc.a.get(), blend ? sc.b.get() : nullptr, 0.3f};
                const Camera cam = makeCamera(view, sc.a->info(), 29, 31);
                RenderSettings s;
                s.interpolation = interp;
                s.classification = pre ? Classification::PreIntegrated : Classification::Point;
                s.skipping = skip;
                const float d = worstOverTargets(s, [&](const RenderSettings& rs) {
                  MapsRun r;
                  r.layers = MapsRun::spec(6);
                  r.maps = renderMaps(v, cam, maps, rs, {{0, 0, 0}, sc.a->brickGrid()}, r.stats,
                                      layers ? &r.layers : nullptr);
                  if (layers) {
                    EXPECT_FALSE(r.layers.pixels.empty());
                  }
                  return r;
                });
                EXPECT_LE(d, kRounding);
                if (!pre) {
                  EXPECT_EQ(d, 0.0f) << "point classification is bit for bit the reference";
                }
                worst = std::max(worst, d);
              }
    }
  std::printf("  opacity maps: max |d| %g\n", worst);
}

// Renderers that own part of the volume (the ranks of a render group) take
// the same pieces in packets as in the scalar loop: the ownership test per lane.
TEST_F(PacketMarcher, PartialRenderersTakeTheSamePieces) {
  const auto ml = makeMarschnerLobb(48);
  const BrickVolumePtr vol = ml->loadAll(0);
  const Vec3i g = vol->brickGrid();
  const Bounds3i parts[] = {{{0, 0, 0}, {g.x / 2, g.y, g.z}},
                            {{g.x / 2, 0, 0}, g},
                            {{0, 0, g.z / 3}, {g.x, g.y / 2, g.z}},
                            {{1, 1, 1}, {2, 2, 2}}};
  for (const bool pre : {false, true}) {
    const TransferTable tf = tableOf(GaussianTransfer::withDefaultColors(6, 0.04f, 0.7f), 0.5f, pre);
    for (const OrbitView& view : kViews)
      for (const Bounds3i& owned : parts) {
        SCOPED_TRACE(testing::Message() << (pre ? "pre-integrated" : "point") << " view " << view.azimuth << ","
                                        << view.zenith << " bricks " << owned.lo.toString() << "-" << owned.hi.toString());
        const Camera cam = makeCamera(view, vol->info(), 41, 41);
        RenderSettings s;
        s.classification = pre ? Classification::PreIntegrated : Classification::Point;
        s.shading = Shading::Phong;
        const float d = worstOverTargets(s, [&](const RenderSettings& rs) {
          ColourRun r;
          r.image = renderPartial({vol.get()}, cam, tf, rs, owned, r.stats);
          return r;
        });
        EXPECT_LE(d, kRounding);
      }
  }
}

// dt = 1e-3 voxel through a homogeneous slab: 17 000 pieces a ray, composited
// in double in both paths (tests/farm/opacity_test.cpp has the analytic value).
TEST_F(PacketMarcher, TinyStepsStayExact) {
  const int n = 17;
  auto vol = farmtest::volumeOf(n, [](int, int, int) { return 0.5f; });
  for (const bool pre : {false, true})
    for (const float alpha : {0.05f, 0.9f, 0.999f}) {
      SCOPED_TRACE(testing::Message() << (pre ? "pre-integrated" : "point") << " alpha " << alpha);
      TransferTable tf = farmtest::constantTable({1, 1, 1}, alpha, 1e-3);
      if (pre) tf.preIntegrate();
      RenderSettings s;
      s.step = 1e-3f;
      s.earlyTermination = 1.0f;
      s.classification = pre ? Classification::PreIntegrated : Classification::Point;
      const Camera cam = makeCamera({0, 0, 1}, vol->info(), 9, 9);
      const float d = worstOverTargets(s, [&](const RenderSettings& rs) {
        ColourRun r;
        r.image = render({vol.get()}, cam, tf, rs, r.stats);
        return r;
      });
      EXPECT_LE(d, kRounding);
      s.marcher = "";
      RenderStats st;
      const PartialImage img = render({vol.get()}, cam, tf, s, st);
      EXPECT_NEAR(img.get(4, 4).a, 1.0 - std::pow(1.0 - alpha, double(n)), 2e-4);
      EXPECT_GT(st.samples, 17000u);
    }
}

// A thresholded scan imported from a .vdb: inactive space is background
// outside the value range (empty), and its bricks are not stored.
TEST_F(PacketMarcher, ThresholdedVdbImportEqualsTheScalarReference) {
  const std::string path = (farmtest::processScratchDir() / "packet-ct.vdb").string();
  DenseVolume ct;
  ct.dims = {45, 38, 33};
  ct.spacing = {1, 1, 1.5f};
  ct.values.assign(size_t(ct.dims.volume()), -1024.0f);
  for (int z = 0; z < ct.dims.z; ++z)
    for (int y = 0; y < ct.dims.y; ++y)
      for (int x = 0; x < ct.dims.x; ++x) {
        const float r = length((Vec3f(float(x), float(y), float(z)) - Vec3f{22, 19, 16}) * ct.spacing);
        float v = -1024.0f;
        if (r < 17) v = 40.0f;
        if (r < 13 && r > 10) v = 300.0f + 900.0f * (13 - r);
        if (r < 4) v = 3000.0f;
        ct.values[ct.index(x, y, z)] = v;
      }
  writeVdb(path, ct, 200.0f, "");
  DatasetSpec d;
  d.source = DatasetSource::Vdb;
  d.files = {path};
  const BrickVolumePtr vol = makeVolumeSource(d)->loadAll(0);
  std::filesystem::remove(path);
  ASSERT_LT(vol->storedBricks(), size_t(vol->brickGrid().volume())) << "empty space is not stored";
  const GaussianTransfer gauss = GaussianTransfer::withDefaultColors(6, 0.05f, 0.9f);
  for (const bool pre : {false, true}) {
    const TransferTable tf = tableOf(gauss, 0.5f, pre);
    for (const OrbitView& view : kViews)
      for (const Shading shading : {Shading::None, Shading::Phong}) {
        SCOPED_TRACE(testing::Message() << (pre ? "pre-integrated" : "point") << " view " << view.azimuth << ","
                                        << view.zenith << (shading == Shading::Phong ? " phong" : ""));
        const Camera cam = makeCamera(view, vol->info(), 33, 35);
        RenderSettings s;
        s.classification = pre ? Classification::PreIntegrated : Classification::Point;
        s.shading = shading;
        RenderStats skipped;
        const float diff = worstOverTargets(s, [&](const RenderSettings& rs) {
          ColourRun r;
          r.image = render({vol.get()}, cam, tf, rs, r.stats);
          skipped = r.stats;
          return r;
        });
        EXPECT_LE(diff, kRounding);
        EXPECT_GT(skipped.bricksSkipped, 0u) << "the packets jump over empty bricks";
      }
  }
}

// The scene's light (a coloured directional light, other Blinn-Phong
// parameters) and clipping (a plane and a cut-away: several kept spans per
// ray, each marched in the ray's lane) in packets, for colour images and maps.
TEST_F(PacketMarcher, SceneLightAndClippingEqualTheScalarReference) {
  const auto tg = makeTaylorGreen(40, 2);
  const BrickVolumePtr a = tg->loadAll(0), b = tg->loadAll(1);
  const SceneSpec scene = farmtest::sceneLightAndClipping();
  const ClipRegion clip = ClipRegion::fromScene(scene, a->info());
  const GaussianTransfer gauss = GaussianTransfer::withDefaultColors(5, 0.05f, 0.6f);
  float worst = 0;
  for (const bool pre : {false, true}) {
    const TransferTable tf = tableOf(gauss, 0.5f, pre);
    std::vector<TransferTable> maps;
    for (int i = 0; i < 3; ++i) maps.push_back(tableOf(GaussianTransfer::singleCurve(5, 0.05f, i), 0.5f, pre));
    for (const OrbitView& view : kViews)
      for (const bool blend : {false, true})
        for (const bool clipped : {false, true})
          for (const Shading shading : {Shading::None, Shading::Phong}) {
            SCOPED_TRACE(testing::Message() << (pre ? "pre-integrated" : "point") << " view " << view.azimuth << ","
                                            << view.zenith << (blend ? " blended" : "") << (clipped ? " clipped" : "")
                                            << (shading == Shading::Phong ? " scene light" : ""));
            const FrameVolume v{a.get(), blend ? b.get() : nullptr, 0.6f};
            const Camera cam = makeCamera(view, a->info(), 39, 27);
            RenderSettings s;
            s.classification = pre ? Classification::PreIntegrated : Classification::Point;
            s.shading = shading;
            FrameEffects fx;
            fx.light = scene.light;
            if (clipped) fx.clip = &clip;
            uint64_t clippedSamples = std::numeric_limits<uint64_t>::max();  // the reference's, once rendered
            const float d = worstOverTargets(s, [&](const RenderSettings& rs) {
              ColourRun r;
              r.image = renderPartial(v, cam, tf, rs, {{0, 0, 0}, a->brickGrid()}, r.stats, fx);
              if (clippedSamples != std::numeric_limits<uint64_t>::max()) {
                EXPECT_EQ(r.stats.clippedSamples, clippedSamples) << "the same pieces clipped away";
              }
              clippedSamples = r.stats.clippedSamples;
              return r;
            });
            EXPECT_LE(d, kRounding);
            if (clipped) {
              EXPECT_GT(clippedSamples, 0u);
            }
            if (!pre && shading == Shading::None) {
              EXPECT_EQ(d, 0.0f) << "point unshaded is bit for bit";
            }
            worst = std::max(worst, d);
            if (shading == Shading::Phong) continue;
            const float dm = worstOverTargets(s, [&](const RenderSettings& rs) {
              MapsRun r;
              r.layers = MapsRun::spec(5);
              r.layers.nodes.resize(3);  // the first 3 of the 5 curves are mapped
              r.maps = renderMaps(v, cam, maps, rs, {{0, 0, 0}, a->brickGrid()}, r.stats, &r.layers,
                                  clipped ? &clip : nullptr);
              return r;
            });
            EXPECT_LE(dm, kRounding);
            if (!pre) {
              EXPECT_EQ(dm, 0.0f);
            }
          }
  }
  std::printf("  scene light and clipping: max |d| %g\n", worst);
}

// Which marcher a setting names, and that asking for a missing one is an error.
TEST_F(PacketMarcher, MarchersAreChosenBySetting) {
  const std::vector<std::string> t = simd::targets();
  EXPECT_STREQ(simd::nameOf(simd::marcherOf("")), t.front().c_str()) << "the best target by default";
  EXPECT_EQ(simd::marcherOf("scalar"), simd::kScalar);
  EXPECT_STREQ(simd::nameOf(simd::marcherOf(t.back())), t.back().c_str());
  EXPECT_THROW(simd::marcherOf("NEON"), std::invalid_argument);
  std::printf("  targets on this CPU: ");
  for (const std::string& n : t) std::printf("%s ", n.c_str());
  std::printf("\n");
}
