// writeVdb -> readVdbInfo -> loadVdb round trips, clipped loading, threshold
// sparsity, anisotropic spacing, brick occupancy, atomic output and errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "farm/io/vdb_file.h"
#include "farm/transfer/transfer_table.h"
#include "io_test_util.h"

using namespace farm;

using iotest::expectError;

namespace {

constexpr float kNoThreshold = -std::numeric_limits<float>::infinity();

// A ball of smoothly varying values in a box of zeros, negative values included.
DenseVolume ballVolume(Vec3i dims, Vec3f spacing = {1, 1, 1}) {
  DenseVolume v;
  v.dims = dims;
  v.spacing = spacing;
  v.values.resize(size_t(dims.volume()));
  const Vec3f c = toFloat(dims) * 0.5f;
  const float r = 0.4f * float(std::min(dims.x, std::min(dims.y, dims.z)));
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        const float d = length(Vec3f(float(x), float(y), float(z)) - c);
        v.values[v.index(x, y, z)] = d < r ? std::sin(0.3f * float(x)) * 5.0f + float(z) * 0.25f + 1.0f : 0.0f;
      }
  return v;
}

std::pair<float, float> rangeOf(const DenseVolume& v) {
  float lo = v.values[0], hi = v.values[0];
  for (float x : v.values) lo = std::min(lo, x), hi = std::max(hi, x);
  return {lo, hi};
}

}  // namespace

TEST(VdbFile, RoundTripKeepsValuesDimsSpacingAndRange) {
  iotest::TempDir dir;
  const DenseVolume src = ballVolume({37, 29, 21}, {0.5f, 0.75f, 2.0f});  // not multiples of 8
  const std::string path = dir.file("ball.vdb");
  const VdbWriteStats stats = writeVdb(path, src, kNoThreshold, "density");
  EXPECT_GT(stats.fileBytes, 0u);
  EXPECT_LT(stats.activeVoxels, stats.totalVoxels);

  const VdbGridInfo gi = readVdbGridInfo(path, "");
  EXPECT_TRUE(gi.fromMetadata);
  EXPECT_EQ(gi.grid, "density");
  const VolumeInfo& info = gi.volume;
  EXPECT_EQ(info.dims, src.dims);
  EXPECT_FLOAT_EQ(info.spacing.x, 0.5f);
  EXPECT_FLOAT_EQ(info.spacing.y, 0.75f);
  EXPECT_FLOAT_EQ(info.spacing.z, 2.0f);
  const auto [lo, hi] = rangeOf(src);
  EXPECT_FLOAT_EQ(info.valueMin, lo);
  EXPECT_FLOAT_EQ(info.valueMax, hi);
  EXPECT_EQ(info.background, 0.0f);

  const auto bv = loadVdb(path, "density", info.voxelBounds(), info);
  for (int z = 0; z < src.dims.z; ++z)
    for (int y = 0; y < src.dims.y; ++y)
      for (int x = 0; x < src.dims.x; ++x) ASSERT_EQ(bv->voxel({x, y, z}), src.at(x, y, z)) << x << "," << y << "," << z;
}

TEST(VdbFile, ClippedLoadReadsOnlyTheRegion) {
  iotest::TempDir dir;
  const DenseVolume src = ballVolume({48, 40, 32});
  const std::string path = dir.file("ball.vdb");
  writeVdb(path, src, kNoThreshold, "");
  const VolumeInfo info = readVdbInfo(path, "");
  const auto full = loadVdb(path, "", info.voxelBounds(), info);
  const Bounds3i region{{5, 3, 9}, {27, 19, 30}};  // not brick aligned
  const auto part = loadVdb(path, "", region, info);
  EXPECT_EQ(part->loaded(), region);
  EXPECT_LT(part->memoryBytes(), full->memoryBytes() / 2);
  size_t inside = 0;
  for (int z = 0; z < src.dims.z; ++z)
    for (int y = 0; y < src.dims.y; ++y)
      for (int x = 0; x < src.dims.x; ++x) {
        const Vec3i p{x, y, z};
        if (region.contains(p)) {
          ASSERT_EQ(part->voxel(p), src.at(x, y, z));
          inside += src.at(x, y, z) != 0;
        } else {
          ASSERT_EQ(part->voxel(p), info.background) << x << "," << y << "," << z;
        }
      }
  EXPECT_GT(inside, 1000u);
  // A region that is widened past the volume (a ghost layer at the edge) is clipped.
  const auto edge = loadVdb(path, "", Bounds3i{{-2, -2, -2}, {10, 10, 10}}, info);
  EXPECT_EQ(edge->loaded(), (Bounds3i{{0, 0, 0}, {10, 10, 10}}));
  const auto none = loadVdb(path, "", Bounds3i{{60, 0, 0}, {70, 10, 10}}, info);
  EXPECT_EQ(none->storedBricks(), 0u);
}

TEST(VdbFile, ThresholdMakesEmptySpaceInactive) {
  iotest::TempDir dir;
  DenseVolume src = ballVolume({24, 24, 24});
  for (float& v : src.values)
    if (v == 0) v = 0.05f;  // noise in the empty space
  const std::string lossless = dir.file("lossless.vdb"), sparse = dir.file("sparse.vdb");
  const VdbWriteStats all = writeVdb(lossless, src, kNoThreshold, "");
  const VdbWriteStats cut = writeVdb(sparse, src, 0.1f, "");
  EXPECT_EQ(all.activeVoxels, all.totalVoxels);
  EXPECT_LT(cut.activeVoxels, all.activeVoxels / 2);
  EXPECT_LT(cut.fileBytes, all.fileBytes);
  const VolumeInfo info = readVdbInfo(sparse, "");
  // The range of the stored (active) voxels; the threshold is the background, below it.
  float activeMin = 1e30f, activeMax = -1e30f;
  for (float v : src.values)
    if (v > 0.1f) activeMin = std::min(activeMin, v), activeMax = std::max(activeMax, v);
  EXPECT_EQ(info.valueMin, activeMin);
  EXPECT_EQ(info.valueMax, activeMax);
  EXPECT_EQ(info.background, 0.1f);
  EXPECT_EQ(cut.background, 0.1f);
  EXPECT_LT(info.normalise(info.background), -TransferTable::kRangeSlack) << "inactive space is empty";
  const auto bv = loadVdb(sparse, "", info.voxelBounds(), info);
  for (int z = 0; z < 24; ++z)
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x) {
        const float v = src.at(x, y, z);
        ASSERT_EQ(bv->voxel({x, y, z}), v <= 0.1f ? 0.1f : v);
      }
  // The active count is what the occupancy reports, brick by brick.
  uint64_t occupied = 0;
  for (const BrickWeight& w : vdbBrickOccupancy(sparse, "", info)) occupied += w.voxels;
  EXPECT_EQ(occupied, cut.activeVoxels);
}

TEST(VdbFile, NonFiniteVoxelsBecomeBackground) {
  iotest::TempDir dir;
  DenseVolume src = ballVolume({16, 16, 16});
  src.values[src.index(8, 8, 8)] = std::numeric_limits<float>::quiet_NaN();
  src.values[src.index(8, 8, 9)] = std::numeric_limits<float>::infinity();
  const std::string path = dir.file("nan.vdb");
  src.values[src.index(3, 9, 8)] = -std::numeric_limits<float>::infinity();
  const VdbWriteStats s = writeVdb(path, src, kNoThreshold, "");
  EXPECT_EQ(s.nonFiniteVoxels, 3u);
  EXPECT_EQ(s.firstNonFinite, Vec3i(8, 8, 8)) << "the first in z, y, x order";
  const VolumeInfo info = readVdbInfo(path, "");
  DenseVolume finite = src;
  for (float& v : finite.values)
    if (!std::isfinite(v)) v = 0;
  EXPECT_EQ(info.valueMin, rangeOf(finite).first);
  EXPECT_EQ(info.valueMax, rangeOf(finite).second);
  EXPECT_EQ(loadVdb(path, "", info.voxelBounds(), info)->voxel({8, 8, 8}), 0.0f);
  // With a threshold they read as the background: empty space.
  const VdbWriteStats t = writeVdb(path, src, 0.5f, "");
  EXPECT_EQ(t.nonFiniteVoxels, 3u);
  const VolumeInfo ti = readVdbInfo(path, "");
  EXPECT_TRUE(std::isfinite(ti.valueMin) && std::isfinite(ti.valueMax));
  const auto tv = loadVdb(path, "", ti.voxelBounds(), ti);
  EXPECT_EQ(tv->voxel({3, 9, 8}), 0.5f);
  EXPECT_TRUE(TransferTable::isEmpty(ti.normalise(tv->voxel({8, 8, 9}))));
}

// A CT scan in Hounsfield units: air -1024, soft tissue about 40, bone 300 to
// 3000. Thresholded at 200 the air and tissue are gone: the background 200 lies
// below the active range, so it is empty space under any transfer function.
TEST(VdbFile, ThresholdedHounsfieldScanKeepsOnlyItsStructures) {
  iotest::TempDir dir;
  DenseVolume ct;
  ct.dims = {40, 40, 40};
  ct.values.assign(size_t(ct.dims.volume()), -1024.0f);
  for (int z = 4; z < 36; ++z)
    for (int y = 4; y < 36; ++y)
      for (int x = 4; x < 36; ++x) {
        const float r = length(Vec3f(float(x), float(y), float(z)) - Vec3f{20, 20, 20});
        ct.values[ct.index(x, y, z)] = r < 14 ? (r > 11 ? 300.0f + 200.0f * (14 - r) : 40.0f) : -1024.0f;
      }
  const std::string path = dir.file("ct.vdb");
  const VdbWriteStats s = writeVdb(path, ct, 200.0f, "");
  EXPECT_EQ(s.background, 200.0f);
  const VolumeInfo info = readVdbInfo(path, "");
  EXPECT_GT(info.valueMin, 200.0f);
  EXPECT_LE(info.valueMax, 900.0f);
  EXPECT_LT(info.normalise(200.0f), -TransferTable::kRangeSlack);
}

TEST(VdbFile, BrickOccupancyMatchesTheVoxels) {
  iotest::TempDir dir;
  const DenseVolume src = ballVolume({40, 33, 20});
  const std::string path = dir.file("ball.vdb");
  writeVdb(path, src, kNoThreshold, "");
  const VolumeInfo info = readVdbInfo(path, "");
  const std::vector<BrickWeight> weights = vdbBrickOccupancy(path, "", info);
  std::vector<uint32_t> expected(size_t(info.brickGrid().volume()), 0);
  const Vec3i g = info.brickGrid();
  for (int z = 0; z < src.dims.z; ++z)
    for (int y = 0; y < src.dims.y; ++y)
      for (int x = 0; x < src.dims.x; ++x)
        if (src.at(x, y, z) != 0) ++expected[size_t(((z / 8) * g.y + y / 8) * g.x + x / 8)];
  size_t nonEmpty = 0;
  for (uint32_t e : expected) nonEmpty += e > 0;
  ASSERT_EQ(weights.size(), nonEmpty);
  for (const BrickWeight& w : weights)
    EXPECT_EQ(w.voxels, expected[size_t((w.brick.z * g.y + w.brick.y) * g.x + w.brick.x)]) << w.brick.toString();
}

TEST(VdbFile, AtomicOutputLeavesNothingOnFailure) {
  iotest::TempDir dir;
  const DenseVolume good = ballVolume({8, 8, 8});
  DenseVolume bad = good;
  bad.values.pop_back();  // inconsistent with dims
  const std::string path = dir.file("out.vdb");
  expectError([&] { writeVdb(path, bad, 0, ""); }, path, "values for dims");
  EXPECT_TRUE(dir.entries().empty());
  expectError([&] { writeVdb(dir.file("no/such/folder/out.vdb"), good, 0, ""); }, "out.vdb", "does not exist");
  // A failing write in the middle (the target is a folder) leaves no temporary behind.
  std::filesystem::create_directory(path);
  expectError([&] { writeVdb(path, good, 0, ""); }, path, "write failed");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.vdb"});
  EXPECT_TRUE(std::filesystem::is_directory(path));
}

TEST(VdbFile, ErrorsNameTheFileAndTheProblem) {
  iotest::TempDir dir;
  const std::string missing = dir.file("missing.vdb");
  expectError([&] { readVdbInfo(missing, ""); }, missing, "no such file");
  const std::string junk = dir.file("junk.vdb");
  iotest::writeText(junk, "this is not a vdb file at all, just text");
  expectError([&] { readVdbInfo(junk, ""); }, junk, "not an OpenVDB file");
  const std::string path = dir.file("ball.vdb");
  writeVdb(path, ballVolume({8, 8, 8}), 0, "temperature");
  expectError([&] { readVdbInfo(path, "density"); }, path, "no grid named 'density' (grids: temperature (float))");
  const VolumeInfo info = readVdbInfo(path, "temperature");
  expectError([&] { loadVdb(path, "density", info.voxelBounds(), info); }, path, "no grid named");
}
