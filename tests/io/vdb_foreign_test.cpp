// VDB files that farm-convert did not write: no volfarm metadata, an active
// bounding box that does not start at a multiple of 8 (leaves and bricks do
// not align), tiles, a non-zero background, other grid types. This is the one
// test TU that includes OpenVDB (to make such files).
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <map>

#include "farm/io/vdb_file.h"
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
