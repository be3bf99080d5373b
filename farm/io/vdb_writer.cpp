// writeVdb: a dense volume as one float grid, with volfarm's metadata.
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <vector>

#include "farm/io/vdb_file.h"
#include "farm/io/vdb_grid.h"

namespace farm {

using namespace vdbfile;

VdbWriteStats writeVdb(const std::string& path, const DenseVolume& v, float threshold, const std::string& gridName) {
  initOnce();
  if (v.dims.x <= 0 || v.dims.y <= 0 || v.dims.z <= 0) fail(path, "cannot write a volume of dims " + v.dims.toString());
  if (v.values.size() != size_t(v.dims.volume()))
    fail(path, "volume has " + std::to_string(v.values.size()) + " values for dims " + v.dims.toString());
  for (int i = 0; i < 3; ++i)
    if (!(v.spacing[i] > 0) || !std::isfinite(v.spacing[i])) fail(path, "bad voxel spacing " + v.spacing.toString());

  VdbWriteStats stats;
  stats.totalVoxels = v.values.size();

  // Without a threshold zeros are inactive background (lossless); with one,
  // everything at or below it is, and the threshold is the background.
  const bool thresholded = threshold > -std::numeric_limits<float>::infinity();
  if (thresholded && !std::isfinite(threshold)) fail(path, "the threshold must be finite");
  const float background = thresholded ? threshold : 0.0f;
  const auto active = [&](float val) { return thresholded ? val > threshold : val != 0.0f; };
  // Data voxels: the active ones, and without a threshold the zeros too.
  const auto isData = [&](float val) { return thresholded ? val > threshold : true; };

  // Leaves are built independently per z row of blocks, then added in order.
  const Vec3i blocks{(v.dims.x + 7) / 8, (v.dims.y + 7) / 8, (v.dims.z + 7) / 8};
  struct Row {
    std::vector<std::unique_ptr<LeafT>> leaves;
    uint64_t active = 0;
    ValueScan scan;
  };
  std::vector<Row> rows(size_t(blocks.z) * blocks.y);
  tbb::parallel_for(size_t(0), rows.size(), [&](size_t rowIndex) {
    Row& row = rows[rowIndex];
    const int bz = int(rowIndex / blocks.y), by = int(rowIndex % blocks.y);
    for (int bx = 0; bx < blocks.x; ++bx) {
      auto leaf = std::make_unique<LeafT>(vdb::Coord(bx * 8, by * 8, bz * 8), background, false);
      for (int z = bz * 8; z < std::min(bz * 8 + 8, v.dims.z); ++z)
        for (int y = by * 8; y < std::min(by * 8 + 8, v.dims.y); ++y)
          for (int x = bx * 8; x < std::min(bx * 8 + 8, v.dims.x); ++x) {
            const float val = v.at(x, y, z);
            if (std::isfinite(val) && !isData(val)) continue;
            row.scan.add(val, {x, y, z});  // counts NaN / Inf, ranges the rest
            if (!std::isfinite(val) || !active(val)) continue;
            leaf->setValueOn(LeafT::coordToOffset(vdb::Coord(x, y, z)), val);
            ++row.active;
          }
      if (!leaf->isEmpty()) row.leaves.push_back(std::move(leaf));
    }
  });

  auto grid = vdb::FloatGrid::create(background);
  grid->setName(gridName.empty() ? "density" : gridName);
  ValueScan scan;
  for (Row& row : rows) {
    for (auto& leaf : row.leaves) grid->tree().addLeaf(leaf.release());
    stats.activeVoxels += row.active;
    scan.merge(row.scan);
  }
  const float lo = scan.any() ? scan.lo : background, hi = scan.any() ? scan.hi : background;  // no data at all
  stats.valueMin = lo;
  stats.valueMax = hi;
  stats.background = background;
  stats.nonFiniteVoxels = scan.nonFinite;
  stats.firstNonFinite = scan.firstNonFinite;

  auto xf = vdb::math::Transform::createLinearTransform(1.0);
  xf->preScale(vdb::Vec3d(v.spacing.x, v.spacing.y, v.spacing.z));
  grid->setTransform(xf);
  grid->insertMeta(kDimsKey, vdb::Vec3IMetadata(vdb::Vec3i(v.dims.x, v.dims.y, v.dims.z)));
  grid->insertMeta(kOriginKey, vdb::Vec3IMetadata(vdb::Vec3i(0, 0, 0)));
  grid->insertMeta(kMinKey, vdb::FloatMetadata(lo));
  grid->insertMeta(kMaxKey, vdb::FloatMetadata(hi));
  grid->insertMeta(kThresholdKey, vdb::FloatMetadata(threshold));
  grid->insertMeta(kFormatKey, vdb::Int32Metadata(kFormat));

  // Atomic output: a temporary file beside the target, renamed on success.
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail(path, "output folder " + dir.string() + " does not exist");
  std::string tmp = (dir / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  const int fd = mkstemp(tmp.data());
  if (fd < 0) fail(path, "cannot create a temporary file in " + dir.string());
  close(fd);
  try {
    vdb::io::File file(tmp);
    file.write({grid});
    file.close();
    // mkstemp makes the file private; a volume is data to share, like any output.
    fs::permissions(tmp, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                             fs::perms::others_read);
    fs::rename(tmp, target);
  } catch (const std::exception& e) {
    fs::remove(tmp, ec);
    fail(path, "write failed (" + quoted(e) + ")");
  }
  stats.fileBytes = fs::file_size(target, ec);
  return stats;
}

}  // namespace farm
