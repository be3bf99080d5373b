// Scene effects in the ray caster's loop (issue 12): what a scene does not ask
// for costs nothing and changes nothing; each effect changes the image where
// it should and only there; an opaque isosurface hides what lies behind it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "farm/isosurface/scene_surfaces.h"
#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "farm/render/raycaster_simd.h"
#include "farm/shading/light.h"
#include "farm/shading/light_volume.h"
#include "farm/volume/generators.h"

using namespace farm;

namespace {

JobSpec jobOf(const std::string& scene, const std::string& effects = "<effects shading=\"phong\"/>",
              const std::string& dataset = "gen:taylor-green") {
  return parseJobString("<job kind=\"image\"><dataset source=\"" + dataset + "\" resolution=\"48\" timesteps=\"1\"/>" +
                            effects + "<transfer curves=\"6\" sigma=\"0.05\"/>" + scene +
                            "<image width=\"64\" height=\"64\"/><keyframe azimuth=\"35\" zenith=\"60\">"
                            "<range index=\"1\" alpha=\"0.3\"/><range index=\"2\" alpha=\"0.5\"/></keyframe></job>",
                        "effects.xml", "/tmp");
}

struct Rendered {
  PartialImage image;
  RenderStats stats;
  Camera camera;
};

// What FrameRenderer does for one rank holding the whole volume.
Rendered renderJob(const JobSpec& job, OrbitView view = {35, 60, 1}, const std::string& marcher = "") {
  const auto source = makeGenerator(job.dataset);
  const auto vol = source->loadAll(0);
  const VolumeInfo& info = source->info();
  const TransferTable tf = makeTransferTable(job, job.keyframes.front().ranges);
  FrameEffects fx;
  fx.light = job.scene.light;
  ClipRegion clip;
  if (job.scene.hasClipping()) fx.clip = &(clip = ClipRegion::fromScene(job.scene, info));
  std::unique_ptr<SceneSurfaces> surfaces;
  std::shared_ptr<const SurfaceScene> scene;
  if (job.scene.hasSurfaces()) {
    surfaces = std::make_unique<SceneSurfaces>(job.scene, info);
    fx.surfaces = (scene = surfaces->forStep(0, *vol)).get();
  }
  std::unique_ptr<LightVolume> light;
  if (job.scene.shadows) {
    const CoarseVolume coarse = coarseVolumeOf(*source, 0, coarseFactorFor(info, job.scene.shadows->step));
    fx.shadows = (light = std::make_unique<LightVolume>(coarse, info, tf, directionalLightOf(job.scene.light).towards)).get();
  }
  Rendered r{{}, {}, makeCamera(view, info, 64, 64)};
  RenderSettings settings = RenderSettings::fromJob(job);
  settings.marcher = marcher;
  r.image = render({vol.get()}, r.camera, tf, settings, r.stats, fx);
  return r;
}

uint64_t effectCounters(const RenderStats& s) {
  return s.surfaceCalls + s.surfaceHits + s.clippedSamples + s.shadowSamples + s.overlayPixels;
}

}  // namespace

// Without a scene, and with a scene that declares nothing that renders, every
// effect counter is zero, no surface library call is made, and the image is
// the plain render bit for bit (the headlight's Blinn-Phong is milestone 1's Phong).
TEST(EffectsInTheLoop, WhatIsNotDeclaredCostsNothing) {
  const Rendered plain = renderJob(jobOf(""));
  EXPECT_EQ(effectCounters(plain.stats), 0u);
  EXPECT_GT(plain.stats.gradients, 0u);
  for (const std::string scene : {"<scene/>", "<scene><light type=\"headlight\"/></scene>"}) {
    const Rendered r = renderJob(jobOf(scene));
    EXPECT_EQ(effectCounters(r.stats), 0u) << scene;
    EXPECT_EQ(maxAbsDifference(r.image, plain.image), 0.0f) << scene;
  }
}

// A clip plane keeps x >= the middle: pixels whose rays stay on the kept side
// inside the volume equal the unclipped render; pixels on the removed side are empty.
TEST(EffectsInTheLoop, AClipPlaneLeavesTheKeptHalfAsItWasAndEmptiesTheOther) {
  const JobSpec plainJob = jobOf(""), clipJob = jobOf("<scene><clip-plane origin=\"0.5 0.5 0.5\" normal=\"1 0 0\" coordinates=\"unit\"/></scene>");
  const OrbitView down{0, 0, 1};  // looking down -z: rays nearly parallel to the plane
  const Rendered plain = renderJob(plainJob, down), clipped = renderJob(clipJob, down);
  EXPECT_GT(clipped.stats.clippedSamples, 0u);
  const VolumeInfo info = makeGenerator(plainJob.dataset)->info();
  const float midWorld = 0.0f;  // the voxel centres are centred at the origin
  int kept = 0, removed = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const Ray r = plain.camera.ray(x, y);
      // x of the ray where it enters and leaves the volume's z extent.
      const float half = info.worldBounds().hi.z;
      const float xa = r.origin.x + r.direction.x * (r.origin.z - half) / -r.direction.z;
      const float xb = r.origin.x + r.direction.x * (r.origin.z + half) / -r.direction.z;
      const float margin = 1.5f * info.spacing.x;  // a piece reaches half a step, trilinear one voxel
      if (std::min(xa, xb) > midWorld + margin) {
        ++kept;
        ASSERT_NEAR(clipped.image.get(x, y).a, plain.image.get(x, y).a, 1e-6) << x << "," << y;
        ASSERT_NEAR(clipped.image.get(x, y).r, plain.image.get(x, y).r, 1e-6) << x << "," << y;
      } else if (std::max(xa, xb) < midWorld - margin) {
        ++removed;
        ASSERT_EQ(clipped.image.get(x, y).a, 0.0f) << x << "," << y;
      }
    }
  EXPECT_GT(kept, 500);
  EXPECT_GT(removed, 500);
}

// An opaque isosurface at v covers the pixels where a volume whose transfer
// function is opaque from v on is opaque, takes no sample behind it, and
// leaves the pixels it does not cover as the plain render.
TEST(EffectsInTheLoop, AnOpaqueIsosurfaceHidesWhatLiesBehindIt) {
  // Sphere shells (values 0.25 .. 1 on [0, 1]): the isosurface at 0.6 is closed
  // inside the volume (an open one, cut by a face, would let rays through).
  const std::string shells = "gen:sphere-shells";
  const std::string iso = "<scene><isosurface value=\"0.6\" color=\"#f08c33\"/></scene>";
  JobSpec surfaceJob = jobOf(iso, "<quality step=\"0.25\"/>", shells);
  surfaceJob.transfer.kind = TransferKind::Piecewise;  // no volume at all: the surface alone
  surfaceJob.transfer.points = {{0.0f, {1, 1, 1}, 0.0f}};
  const Rendered surfaceOnly = renderJob(surfaceJob);
  // The same value as an opaque step of the transfer function (value range [0, 1]).
  JobSpec stepJob = jobOf("", "<quality step=\"0.25\"/>", shells);
  stepJob.transfer.kind = TransferKind::Piecewise;
  stepJob.transfer.points = {{0.0f, {1, 1, 1}, 0.0f}, {0.5999f, {1, 1, 1}, 0.0f}, {0.6f, {1, 1, 1}, 1.0f}, {1.0f, {1, 1, 1}, 1.0f}};
  const Rendered opaqueTf = renderJob(stepJob);
  // Coverage agrees except on the silhouette's pixels.
  int covered = 0, disagree = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const bool a = surfaceOnly.image.get(x, y).a > 0.5f, b = opaqueTf.image.get(x, y).a > 0.5f;
      covered += a;
      disagree += a != b;
    }
  EXPECT_GT(covered, 400);
  std::printf("isosurface covers %d pixels; the opaque transfer function disagrees on %d\n", covered, disagree);
  EXPECT_LT(disagree, covered / 20) << covered << " covered";

  // With the volume visible too: fewer samples (none behind the surface), and
  // the pixels that see no surface are the plain render's.
  const Rendered plain = renderJob(jobOf("", "<effects shading=\"phong\"/>", shells)),
                 both = renderJob(jobOf(iso, "<effects shading=\"phong\"/>", shells));
  EXPECT_LT(both.stats.samples, plain.stats.samples);
  EXPECT_GT(both.stats.surfaceHits, 0u);
  int uncovered = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      if (surfaceOnly.image.get(x, y).a == 0.0f) {
        ++uncovered;
        ASSERT_EQ(both.image.get(x, y).a, plain.image.get(x, y).a) << x << "," << y;
      }
  EXPECT_GT(uncovered, 400);
}

// Shadows only take light away: no pixel gets brighter, lit parts behind
// material from the light get darker, and the loop counts its lookups.
TEST(EffectsInTheLoop, ShadowsOnlyDarken) {
  const std::string light = "<light type=\"scene\" direction=\"0.3 -0.5 -1\"/>";
  const Rendered lit = renderJob(jobOf("<scene>" + light + "</scene>"));
  const Rendered shadowed = renderJob(jobOf("<scene>" + light + "<shadows step=\"1\"/></scene>"));
  EXPECT_GT(shadowed.stats.shadowSamples, 0u);
  EXPECT_EQ(lit.stats.shadowSamples, 0u);
  int darker = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const RGBA a = lit.image.get(x, y), b = shadowed.image.get(x, y);
      ASSERT_EQ(a.a, b.a) << "shadows do not change opacity";
      ASSERT_LE(b.r + b.g + b.b, a.r + a.g + a.b + 1e-5f) << x << "," << y;
      darker += b.r + b.g + b.b < a.r + a.g + a.b - 0.01f;
    }
  EXPECT_GT(darker, 200);
}

// Every effect in the packets (docs/rendering.md, "The inner loop"): clip
// planes, the scene light, shadows, isosurfaces, meshes and the outline are
// marched in SIMD packets on every target this CPU runs, and the image is the
// scalar reference's within float rounding, with the same counters.
TEST(EffectsInTheLoop, EveryEffectIsMarchedInPacketsAndEqualsTheScalarReference) {
  const std::string light = "<light type=\"scene\" direction=\"0.3 -0.5 -1\"/>";
  const std::string clip = "<clip-plane origin=\"0.5 0.5 0.5\" normal=\"1 0 0\" coordinates=\"unit\"/>";
  const std::string iso = "<isosurface value=\"0.5\" normalized=\"true\" color=\"#f08c33\" opacity=\"0.6\"/>";
  const std::string shadows = "<shadows step=\"1\"/>";
  struct Case {
    std::string scene;
    bool shaded;
  };
  const Case cases[] = {
      {"<scene>" + light + clip + "</scene>", true},
      {"<scene>" + light + shadows + "</scene>", true},
      {"<scene>" + light + iso + "</scene>", true},
      {"<scene>" + clip + "<outline/></scene>", false},
      {"<scene>" + light + iso + shadows + "</scene>", false},
      {"<scene>" + light + iso + shadows + clip + "<outline/></scene>", true},
  };
  if (simd::targets().empty()) GTEST_SKIP() << "this CPU has no SIMD target: only the scalar reference renders";
  for (const Case& c : cases) {
    SCOPED_TRACE(c.scene + (c.shaded ? " phong" : ""));
    const JobSpec job = jobOf(c.scene, c.shaded ? "<effects shading=\"phong\"/>" : "");
    const Rendered scalar = renderJob(job, {35, 60, 1}, "scalar");
    EXPECT_EQ(scalar.stats.packetRays, 0u) << "the reference is one ray at a time";
    for (const std::string& target : simd::targets()) {
      SCOPED_TRACE(target);
      const Rendered packets = renderJob(job, {35, 60, 1}, target);
      EXPECT_EQ(packets.stats.packetRays, packets.stats.rays) << "every ray in packets";
      EXPECT_LE(maxAbsDifference(packets.image, scalar.image), 2e-6f);
      EXPECT_EQ(packets.stats.samples, scalar.stats.samples);
      EXPECT_EQ(packets.stats.clippedSamples, scalar.stats.clippedSamples);
      EXPECT_EQ(packets.stats.surfaceHits, scalar.stats.surfaceHits);
      EXPECT_EQ(packets.stats.shadowSamples, scalar.stats.shadowSamples);
      EXPECT_EQ(packets.stats.gradients, scalar.stats.gradients);
    }
  }
}

// The light volume of a homogeneous slab: transmittance (1 - a)^d at depth d
// below the face the light enters, for a light straight down -z.
TEST(LightVolume, HomogeneousSlabAttenuatesExponentially) {
  VolumeInfo info;
  info.dims = {16, 16, 32};
  info.valueMin = 0;
  info.valueMax = 1;
  CoarseVolume coarse;
  coarse.dims = info.dims;
  coarse.values.assign(size_t(info.dims.volume()), 0.5f);
  const float alpha = 0.1f;
  const TransferTable tf([alpha](float) { return ColorAlpha{{1, 1, 1}, alpha}; }, 1.0);
  const LightVolume lv(coarse, info, tf, {0, 0, 1});  // the light is above (+z)
  for (int z : {31, 25, 10, 0}) {
    const double depth = 31 - z;
    EXPECT_NEAR(lv.visibility({8, 8, float(z)}), std::pow(1.0 - alpha, depth), 1e-4) << "z " << z;
  }
}
