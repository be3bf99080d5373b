// VDB files that farm-convert did not write: no volfarm metadata, an active
// bounding box that does not start at a multiple of 8 (leaves and bricks do
// not align), tiles, a non-zero background, other grid types. This is the one
// test TU that includes OpenVDB (to make such files).
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>

#include "farm/io/dataset_source.h"
#include "farm/io/vdb_file.h"
#include "farm/render/frame_setup.h"
#include "farm/transfer/transfer_function.h"
#include "io_test_util.h"

using namespace farm;

namespace {

constexpr float kBackground = 0.5f;
const openvdb::Coord kOrigin(3, -5, 1);  // the active box's minimum: misaligned on purpose
const Vec3i kDims{30, 21, 26};

// Voxels: a gradient in a slab; a tile (an aligned 8^3 block, stored above leaf level); an
// inactive non-background voxel (reads like a level set's interior).
openvdb::FloatGrid::Ptr makeGrid() {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(kBackground);
  grid->setName("smoke");
  grid->setTransform(openvdb::math::Transform::createLinearTransform(0.25));
  auto acc = grid->getAccessor();
  for (int z = 0; z < kDims.z; ++z)
    for (int y = 0; y < kDims.y; ++y)
      for (int x = 0; x < kDims.x; ++x)
        if ((x + 2 * y + 3 * z) % 7 == 0 || x == 0 || x == kDims.x - 1 || y == 0 || y == kDims.y - 1 || z == 0 ||
            z == kDims.z - 1)
          acc.setValue(kOrigin.offsetBy(x, y, z), float(x + y * 0.5 + z * 0.25) - 3.0f);
  grid->tree().fill(openvdb::CoordBBox(openvdb::Coord(8, 0, 8), openvdb::Coord(15, 7, 15)), 9.0f, true);
  acc.setValueOff(kOrigin.offsetBy(5, 5, 5), -2.0f);
  return grid;
}

void write(const std::string& path, openvdb::GridPtrVec grids, bool stats) {
  openvdb::io::File f(path);
  f.setGridStatsMetadataEnabled(stats);
  f.write(grids);
}

}  // namespace

TEST(ForeignVdb, MisalignedGridWithTilesLoadsLikeAnAccessor) {
  iotest::TempDir dir;
  const auto grid = makeGrid();
  ASSERT_GT(grid->tree().activeTileCount(), 0u);
  const auto vec = openvdb::Vec3SGrid::create();
  vec->setName("velocity");
  for (bool stats : {true, false}) {
    SCOPED_TRACE(stats ? "with file_bbox stats" : "without stats");
    const std::string path = dir.file(stats ? "a.vdb" : "b.vdb");
    write(path, {vec, grid}, stats);

    const VdbGridInfo gi = readVdbGridInfo(path, "");  // "" skips the vec3s grid
    EXPECT_EQ(gi.grid, "smoke");
    EXPECT_FALSE(gi.fromMetadata);
    EXPECT_EQ(gi.origin, Vec3i(kOrigin.x(), kOrigin.y(), kOrigin.z()));
    EXPECT_EQ(gi.volume.dims, kDims);
    EXPECT_FLOAT_EQ(gi.volume.spacing.x, 0.25f);
    EXPECT_EQ(gi.volume.background, kBackground);
    EXPECT_FLOAT_EQ(gi.volume.valueMin, -3.0f);
    EXPECT_FLOAT_EQ(gi.volume.valueMax, 29 + 20 * 0.5f + 25 * 0.25f - 3);  // the far corner

    const VolumeInfo& info = gi.volume;
    const auto acc = grid->getConstAccessor();
    for (const Bounds3i region : {info.voxelBounds(), Bounds3i{{4, 2, 3}, {19, 17, 22}}}) {
      const auto bv = loadVdb(path, "smoke", region, info);
      for (int z = 0; z < kDims.z; ++z)
        for (int y = 0; y < kDims.y; ++y)
          for (int x = 0; x < kDims.x; ++x) {
            const Vec3i p{x, y, z};
            const float want = region.contains(p) ? acc.getValue(kOrigin.offsetBy(x, y, z)) : kBackground;
            ASSERT_EQ(bv->voxel(p), want) << x << "," << y << "," << z;
          }
    }

    // Occupancy: active voxels counted per 8^3 brick relative to the origin.
    std::map<std::tuple<int, int, int>, uint32_t> expected;
    for (auto it = grid->tree().cbeginValueOn(); it; ++it) {
      openvdb::CoordBBox b;
      it.getBoundingBox(b);
      for (auto c = b.begin(); c; ++c) {
        const openvdb::Coord r = *c - kOrigin;
        if (r.x() < 0 || r.y() < 0 || r.z() < 0 || r.x() >= kDims.x || r.y() >= kDims.y || r.z() >= kDims.z) continue;
        ++expected[{r.x() / 8, r.y() / 8, r.z() / 8}];
      }
    }
    const std::vector<BrickWeight> weights = vdbBrickOccupancy(path, "smoke", info);
    ASSERT_EQ(weights.size(), expected.size());
    for (const BrickWeight& w : weights)
      EXPECT_EQ(w.voxels, (expected[{w.brick.x, w.brick.y, w.brick.z}])) << w.brick.toString();
  }
}

TEST(ForeignVdb, WrongGridTypesAreNamed) {
  iotest::TempDir dir;
  openvdb::initialize();
  const auto vec = openvdb::Vec3SGrid::create();
  vec->setName("velocity");
  const std::string path = dir.file("vec.vdb");
  write(path, {vec}, true);
  for (const std::string& grid : {std::string(), std::string("velocity")}) {
    try {
      readVdbInfo(path, grid);
      FAIL();
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(grid.empty() ? "no float grid" : "not float"), std::string::npos) << msg;
    }
  }
}

namespace {

// A ball of radius 14 in a 32^3 box, values 100 (centre) down towards 0 at
// its surface, background 0: a fog volume. `poison` voxels get `bad` instead.
openvdb::FloatGrid::Ptr ballGrid(const std::vector<openvdb::Coord>& poison, float bad) {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName("density");
  auto acc = grid->getAccessor();
  for (int z = 0; z < 32; ++z)
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const double r = std::sqrt((x - 15.5) * (x - 15.5) + (y - 15.5) * (y - 15.5) + (z - 15.5) * (z - 15.5));
        if (r < 14) acc.setValue(openvdb::Coord(x, y, z), float(100.0 * (1.0 - r / 14.0)) + 0.5f);
      }
  for (const openvdb::Coord& c : poison) acc.setValue(c, bad);
  return grid;
}

PartialImage renderFile(const std::string& path, OrbitView view) {
  DatasetSpec d;
  d.source = DatasetSource::Vdb;
  d.files = {path};
  const auto src = makeVolumeSource(d);
  const auto vol = src->loadAll(0);
  const GaussianTransfer gauss = GaussianTransfer::withDefaultColors(6, 0.04f, 1.0f);
  const TransferTable tf([&](float x) { return gauss(x); }, 0.5);
  RenderSettings s;
  s.shading = Shading::Phong;  // gradients must not see the bad voxels either
  RenderStats st;
  return render({vol.get()}, makeCamera(view, vol->info(), 64, 64), tf, s, st);
}

}  // namespace

// The file of issue 8: a fog ball with two -Inf voxels crashed farm-render;
// with two +Inf voxels the range became [0, inf] and the image was empty.
// Now both, and NaN, render exactly like the ball without those voxels (they
// read as the background), the range stays finite, and the file says so once.
TEST(ForeignVdb, NonFiniteVoxelsNeverReachTheRangeOrTheRays) {
  iotest::TempDir dir;
  const std::vector<openvdb::Coord> poison{openvdb::Coord(16, 16, 20), openvdb::Coord(12, 15, 16)};
  const std::string clean = dir.file("clean.vdb");
  {
    auto g = ballGrid({}, 0);
    for (const auto& c : poison) g->tree().setValueOff(c, 0.0f);
    write(clean, {g}, true);
  }
  const VdbGridInfo ref = readVdbGridInfo(clean, "");
  for (const float bad : {-std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                          std::numeric_limits<float>::quiet_NaN()}) {
    SCOPED_TRACE(testing::Message() << "voxels of value " << bad);
    const std::string path = dir.file("bad.vdb");
    write(path, {ballGrid(poison, bad)}, true);
    const VdbGridInfo gi = readVdbGridInfo(path, "");
    EXPECT_EQ(gi.nonFiniteVoxels, 2u);
    EXPECT_EQ(gi.firstNonFinite, Vec3i(10, 13, 14)) << "volume index: the active box starts at VDB index (2, 2, 2)";
    EXPECT_EQ(gi.volume.valueMin, ref.volume.valueMin);
    EXPECT_EQ(gi.volume.valueMax, ref.volume.valueMax);
    ASSERT_EQ(gi.warnings.size(), 1u);
    EXPECT_NE(gi.warnings[0].find("2 NaN/Inf voxels (the first at (12, 15, 16), VDB index)"), std::string::npos) << gi.warnings[0];
    const auto vol = loadVdb(path, "", gi.volume.voxelBounds(), gi.volume);
    EXPECT_EQ(vol->nonFiniteVoxels(), 2u);
    for (size_t id = 0; id < vol->storedBricks(); ++id)
      ASSERT_TRUE(std::isfinite(vol->brickMin(int32_t(id))) && std::isfinite(vol->brickMax(int32_t(id))));
    for (const OrbitView view : {OrbitView{30, 60, 1}, OrbitView{0, 0, 1}}) {
      const PartialImage want = renderFile(clean, view), got = renderFile(path, view);
      EXPECT_GT(want.occupiedRect().area(), 0);
      EXPECT_EQ(maxAbsDifference(got, want), 0.0f);
    }
  }
}

TEST(ForeignVdb, BackgroundInsideTheValueRangeIsNamed) {
  iotest::TempDir dir;
  const std::string path = dir.file("smoke.vdb");
  write(path, {makeGrid()}, true);  // background 0.5 inside [-3, 32.25]
  const VdbGridInfo gi = readVdbGridInfo(path, "smoke");
  ASSERT_EQ(gi.warnings.size(), 1u);
  EXPECT_NE(gi.warnings[0].find("inside the value range"), std::string::npos) << gi.warnings[0];
  // A fog volume whose background lies below its range gets no such warning.
  const std::string fog = dir.file("fog.vdb");
  write(fog, {ballGrid({}, 0)}, true);
  EXPECT_TRUE(readVdbGridInfo(fog, "").warnings.empty());
}

// Files of the first farm-convert stored the range of all input voxels (the
// thresholded ones too): their range is read from the voxels again.
TEST(ForeignVdb, OldFarmConvertFilesGetTheirRangeFromTheVoxels) {
  iotest::TempDir dir;
  auto g = ballGrid({}, 0);
  g->insertMeta("volfarm:dims", openvdb::Vec3IMetadata(openvdb::Vec3i(32, 32, 32)));
  g->insertMeta("volfarm:origin", openvdb::Vec3IMetadata(openvdb::Vec3i(0, 0, 0)));
  g->insertMeta("volfarm:value_min", openvdb::FloatMetadata(-1024));
  g->insertMeta("volfarm:value_max", openvdb::FloatMetadata(3000));
  const std::string path = dir.file("old.vdb");
  write(path, {g}, true);
  const VdbGridInfo gi = readVdbGridInfo(path, "");
  EXPECT_FALSE(gi.fromMetadata);
  EXPECT_GT(gi.volume.valueMin, 0.0f);
  EXPECT_LE(gi.volume.valueMax, 100.5f);
  ASSERT_EQ(gi.warnings.size(), 1u);
  EXPECT_NE(gi.warnings[0].find("older farm-convert"), std::string::npos) << gi.warnings[0];
}

// farm-render on the -Inf file, on two ranks: it renders, and the warning
// comes once (rank 0), not once per rank.
TEST(ForeignVdb, FarmRenderWarnsOnceAndRendersTheMinusInfFile) {
  iotest::TempDir dir;
  const std::string vdb = dir.file("ball.vdb"), job = dir.file("ball.xml"), out = dir.file("ball.png");
  write(vdb, {ballGrid({openvdb::Coord(16, 16, 20), openvdb::Coord(12, 15, 16)}, -std::numeric_limits<float>::infinity())},
        true);
  std::ofstream(job) << "<job kind=\"image\"><dataset source=\"vdb\" path=\"ball.vdb\"/>"
                        "<image width=\"64\" height=\"48\"/><keyframe><range index=\"2\" alpha=\"1\"/></keyframe></job>";
  const std::string cmd = std::string(MPIEXEC) + " --allow-run-as-root --oversubscribe -np 2 " + VOLFARM_BINARY_DIR +
                          "/worker/farm-render " + job + " -o " + out + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string text;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
  const int status = pclose(p);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << text;
  EXPECT_TRUE(std::filesystem::exists(out));
  size_t count = 0;
  for (size_t at = text.find("NaN/Inf voxels"); at != std::string::npos; at = text.find("NaN/Inf voxels", at + 1)) ++count;
  EXPECT_EQ(count, 1u) << text;
}
