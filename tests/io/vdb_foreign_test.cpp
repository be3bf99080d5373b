// VDB files that farm-convert did not write: no volfarm metadata, an active
// bounding box that does not start at a multiple of 8 (leaves and bricks do
// not align), tiles, a non-zero background, other grid types. This is the one
// test TU that includes OpenVDB (to make such files), so it also holds the
// per-voxel loader that whole-leaf loading must equal.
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
#include "tests/brick_compare.h"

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

// A box the bricks cannot index, stored in the file's metadata (farm-convert's
// keys or OpenVDB's statistics), is refused with the file's name by both the
// description and the load, before anything is allocated for it. (The fuzzer
// found dims (-40, 1, 1): the brick index asked for 2^64 - 1 entries.)
TEST(ForeignVdb, ImpossibleBoxesInTheMetadataAreRefusedWithTheFile) {
  iotest::TempDir dir;
  constexpr int kMax = std::numeric_limits<int>::max(), kMin = std::numeric_limits<int>::min();
  struct Box {
    const char* what;
    openvdb::Vec3i a, b;  // volfarm origin and dims, or OpenVDB's inclusive min and max
    bool volfarmKeys;
  };
  const std::vector<Box> boxes{
      {"negative dims", {0, 0, 0}, {-40, 1, 1}, true},
      {"negative dims whose product is positive", {0, 0, 0}, {-40, -40, 1}, true},
      {"an empty axis", {0, 0, 0}, {0, 8, 8}, true},
      {"an axis over 2^30", {0, 0, 0}, {(1 << 30) + 1, 1, 1}, true},
      {"a box past int32", {kMax - 4, 0, 0}, {32, 32, 32}, true},
      {"voxels over 2^62 bytes", {0, 0, 0}, {1 << 30, 1 << 30, 1 << 30}, true},
      {"a statistics box of 2^32 voxels", {kMin, 0, 0}, {kMax, 0, 0}, false},
  };
  for (const Box& b : boxes) {
    SCOPED_TRACE(b.what);
    auto g = ballGrid({}, 0);
    if (b.volfarmKeys) {
      g->insertMeta("volfarm:origin", openvdb::Vec3IMetadata(b.a));
      g->insertMeta("volfarm:dims", openvdb::Vec3IMetadata(b.b));
    } else {
      g->insertMeta(openvdb::GridBase::META_FILE_BBOX_MIN, openvdb::Vec3IMetadata(b.a));
      g->insertMeta(openvdb::GridBase::META_FILE_BBOX_MAX, openvdb::Vec3IMetadata(b.b));
    }
    const std::string path = dir.file("box.vdb");
    write(path, {g}, false);
    for (int call = 0; call < 2; ++call) {
      try {
        if (call == 0) {
          (void)readVdbGridInfo(path, "");
        } else {
          VolumeInfo info;
          info.dims = {32, 32, 32};
          (void)loadVdb(path, "", info.voxelBounds(), info);
        }
        ADD_FAILURE() << (call == 0 ? "readVdbGridInfo" : "loadVdb") << " accepted it";
      } catch (const std::runtime_error& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find(path), std::string::npos) << msg;
        EXPECT_TRUE(msg.find("impossible box") != std::string::npos || msg.find("too large") != std::string::npos)
            << msg;
      }
    }
  }
  // The fuzzer's own find, kept in its seeds (farm-convert's keys, dims (-40, 1, 1)).
  const std::string seed = std::string(VOLFARM_TEST_DATA) + "/fuzz/vdb_file/crash-negative-dims.vdb";
  EXPECT_THROW((void)readVdbGridInfo(seed, ""), std::runtime_error);
  // The same keys with a box that fits load as before.
  auto g = ballGrid({}, 0);
  g->insertMeta("volfarm:origin", openvdb::Vec3IMetadata(openvdb::Vec3i(0, 0, 0)));
  g->insertMeta("volfarm:dims", openvdb::Vec3IMetadata(openvdb::Vec3i(32, 32, 32)));
  const std::string path = dir.file("fits.vdb");
  write(path, {g}, false);
  EXPECT_EQ(readVdbGridInfo(path, "").volume.dims, (Vec3i{32, 32, 32}));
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

// ---- whole-leaf loading against the per-voxel loading it replaced ------------

namespace {

// The loader before whole-leaf copies (kept here as the reference): every
// voxel of every leaf and tile inside the region through setVoxel, as an
// accessor reads it.
std::shared_ptr<BrickVolume> loadPerVoxel(const std::string& path, const VdbGridInfo& gi, const Bounds3i& region) {
  openvdb::io::File file(path);
  file.open();
  const auto fg = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid(gi.grid));
  const openvdb::FloatTree& tree = fg->tree();
  const float bg = fg->background();
  auto volume = std::make_shared<BrickVolume>(gi.volume, region);
  const Bounds3i r = volume->loaded();
  const Vec3i o = gi.origin;
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf)
    for (openvdb::Index n = 0; n < openvdb::FloatTree::LeafNodeType::SIZE; ++n) {
      const float v = leaf->getValue(n);
      if (v == bg) continue;
      const openvdb::Coord c = leaf->offsetToGlobalCoord(n);
      const Vec3i p = Vec3i{c.x(), c.y(), c.z()} - o;
      if (r.contains(p)) volume->setVoxel(p, v);
    }
  auto tile = tree.cbeginValueAll();
  tile.setMaxDepth(openvdb::FloatTree::ValueAllCIter::LEAF_DEPTH - 1);
  for (; tile; ++tile) {
    if (*tile == bg) continue;
    openvdb::CoordBBox b;
    tile.getBoundingBox(b);
    for (int z = b.min().z(); z <= b.max().z(); ++z)
      for (int y = b.min().y(); y <= b.max().y(); ++y)
        for (int x = b.min().x(); x <= b.max().x(); ++x) {
          const Vec3i p = Vec3i{x, y, z} - o;
          if (r.contains(p)) volume->setVoxel(p, *tile);
        }
  }
  volume->finalize();
  return volume;
}

// A field with everything a loader meets: values of both signs, exact
// background values among active voxels, NaN and +-Inf, inactive voxels that
// differ from the background (a level set's interior), a leaf whose active
// voxels all equal the background, tiles of one leaf (8^3) and an inactive
// 128^3 tile that the volume cuts.
openvdb::FloatGrid::Ptr everythingGrid(openvdb::Coord origin, Vec3i dims, float background) {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(background);
  grid->setName("density");
  auto acc = grid->getAccessor();
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        const int h = int(((unsigned(x) * 73856093u) ^ (unsigned(y) * 19349663u) ^ (unsigned(z) * 83492791u)) & 0x7fffffffu);
        const openvdb::Coord c = origin.offsetBy(x, y, z);
        if (h % 5 == 0) continue;  // untouched: background
        float v = std::sin(0.37f * x) * 3 + std::cos(0.21f * y) - 0.05f * z;
        if (h % 11 == 0) v = background;
        if (h % 97 == 0) v = std::numeric_limits<float>::quiet_NaN();
        if (h % 101 == 0) v = (h & 1 ? 1 : -1) * std::numeric_limits<float>::infinity();
        if (h % 7 == 0)
          acc.setValueOff(c, v - 10);  // inactive, not background
        else
          acc.setValue(c, v);
      }
  // Leaf-aligned blocks inside the volume: one whose active voxels all hold
  // the background, an active tile and an inactive NaN tile.
  const auto aligned = [](int v) { return (v + 15) & ~7; };  // a multiple of 8, at least v + 8
  const openvdb::Coord a(aligned(origin.x()), aligned(origin.y()), aligned(origin.z()));
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) acc.setValue(a.offsetBy(16 + x, 8 + y, z), background);
  grid->tree().fill(openvdb::CoordBBox(a, a.offsetBy(7)), 9.0f, true);
  grid->tree().fill(openvdb::CoordBBox(a.offsetBy(8, 8, 0), a.offsetBy(15, 15, 7)),
                    std::numeric_limits<float>::quiet_NaN(), false);
  grid->tree().addTile(2, openvdb::Coord(-128, 0, 0), -4.0f, false);  // x in [-128, 0), inactive
  return grid;
}

}  // namespace

namespace {

// Whole, clipped at odd places, and the regions of 2- and 3-rank splits.
std::vector<Bounds3i> testRegions(const VolumeInfo& info) {
  std::vector<Bounds3i> regions{info.voxelBounds(), {{4, 2, 3}, {19, 17, 22}}, {{8, 8, 8}, {40, 33, 25}},
                                {{0, 0, 0}, {9, 37, 29}},     {{-3, -3, -3}, {1, 1, 1}}, {{44, 36, 28}, {60, 60, 60}}};
  for (const Bounds3i& b : {Bounds3i{{0, 0, 0}, {3, 5, 4}}, Bounds3i{{3, 0, 0}, {6, 5, 4}}, Bounds3i{{2, 2, 0}, {4, 5, 4}}})
    for (int ghost : {1, 2})  // as worker::voxelRegion makes them
      regions.push_back(Bounds3i{{b.lo.x * 8 - ghost, b.lo.y * 8 - ghost, b.lo.z * 8 - ghost},
                                 {b.hi.x * 8 + ghost, b.hi.y * 8 + ghost, b.hi.z * 8 + ghost}}
                            .intersect(info.voxelBounds()));
  return regions;
}

openvdb::FloatGrid::Ptr pinnedEverythingGrid(openvdb::Coord origin, Vec3i dims, float background) {
  auto grid = everythingGrid(origin, dims, background);
  // The volume is the active box: pin it with active corners at origin and origin + dims - 1.
  grid->tree().setValueOn(origin, 1.25f);
  grid->tree().setValueOn(origin.offsetBy(dims.x - 1, dims.y - 1, dims.z - 1), -1.25f);
  return grid;
}

void expectLoadsLikePerVoxel(const std::string& path, const std::string& grid, const std::string& what) {
  const VdbGridInfo gi = readVdbGridInfo(path, grid);
  for (const Bounds3i& region : testRegions(gi.volume))
    farmtest::expectSameBricks(*loadVdb(path, grid, region, gi.volume), *loadPerVoxel(path, gi, region),
                               what + ", region " + region.toString());
}

}  // namespace

TEST(WholeLeafLoading, EqualsPerVoxelLoadingOnAlignedMisalignedTiledAndClippedFiles) {
  iotest::TempDir dir;
  const Vec3i dims{45, 37, 29};  // not multiples of 8
  for (const openvdb::Coord origin : {openvdb::Coord(0, 0, 0), openvdb::Coord(3, -5, 1), openvdb::Coord(-9, 7, -13)})
    for (const float background : {0.0f, 0.5f}) {
      const std::string path = dir.file("everything.vdb");
      write(path, {pinnedEverythingGrid(origin, dims, background)}, true);
      const VdbGridInfo gi = readVdbGridInfo(path, "");
      ASSERT_EQ(gi.volume.dims, dims);
      ASSERT_EQ(gi.origin, Vec3i(origin.x(), origin.y(), origin.z()));
      ASSERT_EQ(vdbLeafReading(path, ""), VdbLeafReading::Direct);
      expectLoadsLikePerVoxel(path, "", "origin " + Vec3i(origin.x(), origin.y(), origin.z()).toString() +
                                            ", background " + std::to_string(background));
    }
}

// The direct reader decodes with OpenVDB's own decoder whatever the file's
// compression and precision; an instanced grid goes through OpenVDB's
// delayed loading, which must load alike.
TEST(WholeLeafLoading, EveryCompressionHalfFloatsAndInstancedGrids) {
  iotest::TempDir dir;
  const Vec3i dims{45, 37, 29};
  const openvdb::Coord origin(3, -5, 1);
  using openvdb::io::COMPRESS_ACTIVE_MASK, openvdb::io::COMPRESS_BLOSC, openvdb::io::COMPRESS_NONE, openvdb::io::COMPRESS_ZIP;
  for (const uint32_t compression : {uint32_t(COMPRESS_BLOSC), uint32_t(COMPRESS_ZIP | COMPRESS_ACTIVE_MASK),
                                     uint32_t(COMPRESS_NONE), uint32_t(COMPRESS_ACTIVE_MASK)})
    for (const bool half : {false, true}) {
      const std::string path = dir.file("c.vdb");
      auto grid = pinnedEverythingGrid(origin, dims, 0.5f);
      grid->setSaveFloatAsHalf(half);
      openvdb::io::File f(path);
      f.setCompression(compression);
      f.write({grid});
      f.close();
      ASSERT_EQ(vdbLeafReading(path, ""), VdbLeafReading::Direct);
      expectLoadsLikePerVoxel(path, "", "compression " + std::to_string(compression) + (half ? ", half floats" : ""));
    }
  // Two grids sharing one tree: the second is written as an instance of the first.
  const std::string path = dir.file("instanced.vdb");
  auto a = pinnedEverythingGrid(origin, dims, 0.5f);
  auto b = a->copyGrid();  // shares the tree
  b->setName("shared");
  write(path, {a, b}, true);
  EXPECT_EQ(vdbLeafReading(path, "density"), VdbLeafReading::Direct);
  ASSERT_EQ(vdbLeafReading(path, "shared"), VdbLeafReading::OpenVdb);
  expectLoadsLikePerVoxel(path, "shared", "instanced grid");
}

// Files OpenVDB wrote in every compression, with half floats, two grids and an
// instance, cut short anywhere: refused by the layout check in one short line
// ("not a complete OpenVDB file ... (truncated?)") before OpenVDB reads them.
TEST(TruncatedForeignFiles, EveryCompressionCutAnywhereIsRefused) {
  iotest::TempDir dir;
  const Vec3i dims{45, 37, 29};
  const openvdb::Coord origin(3, -5, 1);
  using openvdb::io::COMPRESS_ACTIVE_MASK, openvdb::io::COMPRESS_BLOSC, openvdb::io::COMPRESS_NONE, openvdb::io::COMPRESS_ZIP;
  int files = 0;
  for (const uint32_t compression : {uint32_t(COMPRESS_BLOSC), uint32_t(COMPRESS_ZIP | COMPRESS_ACTIVE_MASK),
                                     uint32_t(COMPRESS_NONE), uint32_t(COMPRESS_ACTIVE_MASK)})
    for (const bool half : {false, true}) {
      const std::string whole = dir.file("whole.vdb"), cut = dir.file("cut.vdb");
      auto a = pinnedEverythingGrid(origin, dims, 0.5f);
      a->setSaveFloatAsHalf(half);
      auto b = a->copyGrid();  // an instance of the first
      b->setName("shared");
      openvdb::io::File f(whole);
      f.setCompression(compression);
      f.write({a, b});
      f.close();
      ++files;
      std::ifstream in(whole, std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      EXPECT_NO_THROW(readVdbGridInfo(whole, "")) << "compression " << compression;
      for (size_t n = 0; n < bytes.size(); n += (n < 300 ? 3 : bytes.size() / 30)) {
        SCOPED_TRACE("compression " + std::to_string(compression) + (half ? ", half" : "") + ", cut at " +
                     std::to_string(n) + " of " + std::to_string(bytes.size()));
        std::ofstream(cut, std::ios::binary) << bytes.substr(0, n);
        for (const std::string grid : {"", "shared"})
          try {
            readVdbGridInfo(cut, grid);
            ADD_FAILURE() << "read a cut file";
          } catch (const std::runtime_error& e) {
            const std::string msg = e.what();
            EXPECT_LT(msg.size(), 300u) << msg.substr(0, 400);
            EXPECT_TRUE(msg.find("not a complete OpenVDB file") != std::string::npos ||
                        msg.find("it is empty") != std::string::npos) << msg;
          }
      }
    }
  EXPECT_EQ(files, 8);
}
