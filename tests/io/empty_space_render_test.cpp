// Messy real data, rendered: a thresholded scan whose range straddles 0 and a
// binary mask (a flat value range). Space that a threshold made inactive is
// empty in every render, whatever the transfer function, and is skipped
// (issue 8; VolumeInfo, "Value range and empty space").
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "farm/io/dataset_source.h"
#include "farm/io/vdb_file.h"
#include "farm/render/frame_setup.h"
#include "farm/transfer/transfer_function.h"
#include "io_test_util.h"

using namespace farm;

namespace {

const Vec3f kCentre{24, 22, 20};  // index space; spacing (1, 1, 1.5)

// A CT-like volume in Hounsfield units: air -1024 around a body of soft tissue
// (40) with a bone shell (300 .. 3000) and a dense core.
DenseVolume hounsfieldPhantom() {
  DenseVolume ct;
  ct.dims = {48, 44, 40};
  ct.spacing = {1, 1, 1.5f};
  ct.values.assign(size_t(ct.dims.volume()), -1024.0f);
  for (int z = 0; z < ct.dims.z; ++z)
    for (int y = 0; y < ct.dims.y; ++y)
      for (int x = 0; x < ct.dims.x; ++x) {
        const Vec3f d = (Vec3f(float(x), float(y), float(z)) - kCentre) * ct.spacing;
        const float r = length(d);
        float v = -1024.0f;
        if (r < 18) v = 40.0f;                                  // soft tissue
        if (r < 14 && r > 11) v = 300.0f + 900.0f * (14 - r);  // bone shell
        if (r < 4) v = 3000.0f;                                 // dense core
        ct.values[ct.index(x, y, z)] = v;
      }
  return ct;
}

std::shared_ptr<const VolumeSource> sourceOf(const std::string& path) {
  DatasetSpec d;
  d.source = DatasetSource::Vdb;
  d.files = {path};
  return makeVolumeSource(d);
}

TransferTable tableOf(const std::function<ColorAlpha(float)>& f) { return TransferTable(f, 0.5); }

// Every curve visible, curve 0 (the lowest values) fully opaque.
TransferTable everyCurveOpaque() {
  const GaussianTransfer tf = GaussianTransfer::withDefaultColors(6, 0.04f, 1.0f);
  return tableOf([tf](float x) { return tf(x); });
}
// Opacity 0.2 for every value of the range: classifies everything it is given.
TransferTable everythingHazy() {
  return tableOf([](float) { return ColorAlpha{{1, 1, 1}, 0.2f}; });
}

struct View {
  PartialImage image;
  Camera camera;
  RenderStats stats;
};

View renderOf(const VolumeSource& src, const TransferTable& tf, OrbitView ov) {
  const auto vol = src.loadAll(0);
  RenderSettings s;
  s.step = float(tf.step());
  View v{{}, makeCamera(ov, vol->info(), 64, 64), {}};
  v.image = render({vol.get()}, v.camera, tf, s, v.stats);
  return v;
}

// Pixels whose ray passes further than `radius` (world) from the phantom's centre.
template <class F>
void forPixelsOutside(const View& v, const VolumeInfo& info, float radius, F&& f) {
  const Vec3f c = info.voxelZeroWorld() + kCentre * info.spacing;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const Ray r = v.camera.ray(x, y);
      const Vec3f toC = c - r.origin;
      const float miss = length(toC - r.direction * dot(toC, r.direction));
      if (miss > radius) f(x, y);
    }
}

}  // namespace

TEST(EmptySpace, ThresholdedScanIsEmptyOutsideItsStructuresAndSkipped) {
  iotest::TempDir dir;
  const DenseVolume ct = hounsfieldPhantom();
  const std::string cut = dir.file("ct-200.vdb"), whole = dir.file("ct.vdb");
  writeVdb(cut, ct, 200.0f, "");
  writeVdb(whole, ct, -std::numeric_limits<float>::infinity(), "");
  const auto thresholded = sourceOf(cut), full = sourceOf(whole);
  EXPECT_GT(thresholded->info().valueMin, 200.0f) << "the range describes the active voxels";
  EXPECT_EQ(thresholded->info().valueMax, 3000.0f);
  EXPECT_EQ(full->info().valueMin, -1024.0f);

  for (const OrbitView ov : {OrbitView{30, 60, 1}, OrbitView{0, 90, 1}, OrbitView{0, 0, 1}}) {
    SCOPED_TRACE(testing::Message() << "view " << ov.azimuth << ", " << ov.zenith);
    for (const TransferTable& tf : {everyCurveOpaque(), everythingHazy()}) {
      const View v = renderOf(*thresholded, tf, ov);
      ASSERT_GT(v.image.occupiedRect().area(), 0) << "the bone shell shows";
      int outside = 0;
      // Beyond the bone shell (radius 14, plus a voxel and a half for the reconstruction) nothing at all.
      forPixelsOutside(v, thresholded->info(), 16.5f, [&](int x, int y) {
        ++outside;
        ASSERT_EQ(v.image.get(x, y).a, 0.0f) << "pixel " << x << "," << y;
      });
      EXPECT_GT(outside, 1000);
      EXPECT_GT(v.stats.bricksSkipped, 0u) << "inactive space is skipped";
    }
    // The same scan without the threshold: air and tissue are data, and a
    // transfer function that classifies them shows them (the check can fail).
    const View hazy = renderOf(*full, everythingHazy(), ov);
    int hazyOutside = 0;
    forPixelsOutside(hazy, full->info(), 16.5f, [&](int x, int y) { hazyOutside += hazy.image.get(x, y).a > 0.1f; });
    EXPECT_GT(hazyOutside, 500);
  }
}

// A binary mask: every active voxel is 1. The flat range [1, 1] maps 1 to 1/2
// and the background outside it: the mask shows under curves around the
// middle, with the first curve off, and nothing else does.
TEST(EmptySpace, BinaryMaskWithAFlatRangeIsVisible) {
  iotest::TempDir dir;
  DenseVolume mask;
  mask.dims = {32, 32, 32};
  mask.values.resize(size_t(mask.dims.volume()));
  for (int z = 0; z < 32; ++z)
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x)
        mask.values[mask.index(x, y, z)] = length(Vec3f(float(x), float(y), float(z)) - Vec3f{15.5f, 15.5f, 15.5f}) < 10 ? 1.0f : 0.0f;
  const std::string path = dir.file("mask.vdb");
  writeVdb(path, mask, 0.5f, "mask");
  const auto src = sourceOf(path);
  const VolumeInfo& info = src->info();
  EXPECT_EQ(info.valueMin, 1.0f);
  EXPECT_EQ(info.valueMax, 1.0f);
  EXPECT_FLOAT_EQ(info.normalise(1.0f), 0.5f);
  EXPECT_TRUE(TransferTable::isEmpty(info.normalise(info.background)));

  // Curves 2 and 3 of 6 (centres 3/7 and 4/7) on, curve 0 off.
  const GaussianTransfer gauss(6, 0.06f, std::vector<Color>(6, Color{1, 1, 1}), {0, 0, 1, 1, 0, 0});
  const View v = renderOf(*src, tableOf([gauss](float x) { return gauss(x); }), {30, 60, 1});
  EXPECT_GT(v.image.get(32, 32).a, 0.9f) << "the mask is solid";
  float outside = 0;
  const Vec3f c = info.voxelZeroWorld() + Vec3f{15.5f, 15.5f, 15.5f} * info.spacing;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const Ray r = v.camera.ray(x, y);
      const Vec3f toC = c - r.origin;
      if (length(toC - r.direction * dot(toC, r.direction)) > 12) outside = std::max(outside, v.image.get(x, y).a);
    }
  EXPECT_EQ(outside, 0.0f);
}
