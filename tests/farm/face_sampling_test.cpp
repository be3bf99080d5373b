// Samples at the volume's faces: a camera move of 0.001 degree must not change
// the picture. Thin slabs, the poles and views straight along an axis used to
// keep or drop a sample on a face by float rounding (issue 8).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "farm/render/frame_setup.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"

using namespace farm;

namespace {

// Largest difference in 8-bit levels of the pictures a user sees (black background).
int levelDifference(const PartialImage& a, const PartialImage& b) {
  const ImageRGB8 p = toRGB8(a, {0, 0, 0}), q = toRGB8(b, {0, 0, 0});
  int worst = 0;
  for (size_t i = 0; i < p.rgb.size(); ++i) worst = std::max(worst, std::abs(int(p.rgb[i]) - int(q.rgb[i])));
  return worst;
}

PartialImage renderAt(const BrickVolume& v, const TransferTable& tf, OrbitView view, int w, int h,
                      Shading shading = Shading::None) {
  RenderSettings s;
  s.step = float(tf.step());
  s.shading = shading;
  RenderStats st;
  return render({&v}, makeCamera(view, v.info(), w, h), tf, s, st);
}

// A slab `thickness` voxels thin along `axis`, 64 x 64 across, holding a radial
// ramp 0..100 in its plane (the same in every layer).
std::shared_ptr<BrickVolume> slab(int axis, int thickness) {
  VolumeInfo info;
  info.name = "slab";
  info.dims = {64, 64, 64};
  info.dims[axis] = thickness;
  info.valueMin = 0;
  info.valueMax = 100;
  auto v = std::make_shared<BrickVolume>(info, info.voxelBounds());
  v->fill([axis](int i, int j, int k) {
    const int c[3] = {i, j, k};
    const int u = c[(axis + 1) % 3], w = c[(axis + 2) % 3];
    const double r = std::hypot(u - 31.5, w - 31.5) / (31.5 * std::sqrt(2.0));
    return float(100.0 * r);
  });
  v->finalize();
  return v;
}

// Views that look along each axis (both directions) and a few oblique ones.
std::vector<OrbitView> viewsAround() {
  std::vector<OrbitView> out;
  for (float zenith : {0.0f, 180.0f}) out.push_back({0, zenith, 1});
  for (float azimuth : {0.0f, 90.0f, 180.0f, 270.0f}) out.push_back({azimuth, 90, 1});
  out.push_back({30, 60, 1});
  out.push_back({200, 120, 1});
  return out;
}

// Returns the largest difference seen (also reported on failure).
int expectStableUnderTinyMoves(const BrickVolume& v, const TransferTable& tf, const OrbitView& view, int w, int h,
                               int maxLevels, Shading shading = Shading::None) {
  const PartialImage base = renderAt(v, tf, view, w, h, shading);
  EXPECT_TRUE(farmtest::premultipliedValid(base));
  int worst = 0;
  for (const OrbitView moved : {OrbitView{view.azimuth + 0.001f, view.zenith, 1},
                                OrbitView{view.azimuth, view.zenith > 90 ? view.zenith - 0.001f : view.zenith + 0.001f, 1}}) {
    const int d = levelDifference(base, renderAt(v, tf, moved, w, h, shading));
    worst = std::max(worst, d);
    EXPECT_LE(d, maxLevels) << "view (" << view.azimuth << ", " << view.zenith << ") against (" << moved.azimuth
                            << ", " << moved.zenith << ") differs by " << d << " levels";
  }
  return worst;
}

}  // namespace

TEST(FaceSampling, ThinSlabsAreStableUnderTinyCameraMoves) {
  const TransferTable tf = farmtest::gaussianTable(6, 0.04f, 1.0f, 0.5);
  for (int axis = 0; axis < 3; ++axis)
    for (int thickness : {1, 2}) {
      SCOPED_TRACE(testing::Message() << "slab along axis " << axis << ", " << thickness << " voxel(s) thick");
      const auto v = slab(axis, thickness);
      int worst = 0;
      for (const OrbitView& view : viewsAround()) worst = std::max(worst, expectStableUnderTinyMoves(*v, tf, view, 96, 96, 8));
      std::printf("slab axis %d thickness %d: largest change under a 0.001 degree move %d levels\n", axis, thickness, worst);
    }
}

// A 1-voxel slab is one voxel thick: voxel i covers [i - 1/2, i + 1/2] on every
// axis (docs/rendering.md), so a ray crossing it at angle theta to its normal
// travels 1 / cos(theta) voxels through it, whatever the step.
TEST(FaceSampling, OneVoxelSlabIsASmoothSlabOneVoxelThick) {
  const float alpha = 0.3f;
  for (double step : {0.5, 0.3, 1.0}) {
    const TransferTable tf = farmtest::constantTable({1, 1, 1}, alpha, step);
    const auto v = slab(2, 1);
    const Camera cam = makeCamera({0, 0, 1}, v->info(), 64, 64);
    const PartialImage img = renderAt(*v, tf, {0, 0, 1}, 64, 64);
    int inside = 0;
    for (int y = 16; y < 48; ++y)
      for (int x = 16; x < 48; ++x) {
        const double cosTheta = std::fabs(cam.ray(x, y).direction.z);
        const double expected = 1.0 - std::pow(1.0 - alpha, 1.0 / cosTheta);
        ASSERT_NEAR(img.get(x, y).a, expected, 2e-3) << "pixel " << x << "," << y << " step " << step;
        ++inside;
      }
    EXPECT_EQ(inside, 32 * 32);
  }
}

// Marschner-Lobb's bottom face (z = -1) holds its highest values: with an
// opaque top curve the faces are opaque, the case that flickered.
TEST(FaceSampling, PolesAndAxisViewsOfOpaqueFacesAreStable) {
  const auto vol = makeMarschnerLobb(96)->loadAll(0);
  for (float alpha : {1.0f, 0.3f}) {
    const TransferTable tf = farmtest::gaussianTable(6, 0.04f, alpha, 0.5);
    for (const OrbitView& view : viewsAround()) {
      SCOPED_TRACE(testing::Message() << "curve opacity " << alpha);
      const int worst = expectStableUnderTinyMoves(*vol, tf, view, 200, 150, 8);
      std::printf("Marschner-Lobb 96^3, opacity %.1f, view (%g, %g): largest change %d levels\n", alpha, view.azimuth,
                  view.zenith, worst);
    }
  }
}

// Headlight shading is continuous in the camera too: a ten times smaller move
// changes the picture about ten times less (no sample jumps in or out). Its
// change per degree can be steep where the gradient nearly vanishes (the
// normal turns fast there): at Marschner-Lobb's faces, 23 levels for 0.001
// degree at zenith 180, measured.
TEST(FaceSampling, ShadedPolesAndAxisViewsAreContinuous) {
  const auto vol = makeMarschnerLobb(96)->loadAll(0);
  const TransferTable tf = farmtest::gaussianTable(6, 0.04f, 1.0f, 0.5);
  for (const OrbitView& view : viewsAround()) {
    const PartialImage base = renderAt(*vol, tf, view, 200, 150, Shading::Phong);
    ASSERT_TRUE(farmtest::premultipliedValid(base));
    int change[2];
    int i = 0;
    for (const float delta : {0.001f, 0.0001f}) {
      const OrbitView moved{view.azimuth, view.zenith > 90 ? view.zenith - delta : view.zenith + delta, 1};
      change[i++] = levelDifference(base, renderAt(*vol, tf, moved, 200, 150, Shading::Phong));
    }
    std::printf("Marschner-Lobb 96^3 with Phong, view (%g, %g): change %d levels for 0.001 degree, %d for 0.0001\n",
                view.azimuth, view.zenith, change[0], change[1]);
    EXPECT_LE(change[1], change[0] / 4 + 2) << "view (" << view.azimuth << ", " << view.zenith << ")";
  }
}
