// The only translation unit of farm/ that includes OpenVDB (see vdb_file.h).
#include "farm/io/vdb_file.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>

namespace farm {
namespace {

namespace vdb = openvdb;
using FloatTree = vdb::FloatTree;
using LeafT = FloatTree::LeafNodeType;

constexpr const char* kDimsKey = "volfarm:dims";
constexpr const char* kOriginKey = "volfarm:origin";
constexpr const char* kMinKey = "volfarm:value_min";
constexpr const char* kMaxKey = "volfarm:value_max";
constexpr const char* kThresholdKey = "volfarm:threshold";
constexpr const char* kFormatKey = "volfarm:format";
// 2: the value range is that of the data voxels and a threshold is the
// background. Files of format 1 (no key) have the range of all input voxels.
constexpr int kFormat = 2;

void initOnce() {
  static std::once_flag once;
  std::call_once(once, [] { vdb::initialize(); });
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

Vec3i toVec(const vdb::Coord& c) { return {c.x(), c.y(), c.z()}; }
vdb::Coord toCoord(Vec3i v) { return vdb::Coord(v.x, v.y, v.z); }

bool metaVec3i(const vdb::GridBase& g, const char* key, Vec3i& out) {
  const auto m = g[key];
  if (!m || m->typeName() != vdb::Vec3IMetadata::staticTypeName()) return false;
  const vdb::Vec3i v = static_cast<const vdb::Vec3IMetadata&>(*m).value();
  out = {v.x(), v.y(), v.z()};
  return true;
}

bool metaInt(const vdb::GridBase& g, const char* key, int& out) {
  const auto m = g[key];
  if (!m || m->typeName() != vdb::Int32Metadata::staticTypeName()) return false;
  out = static_cast<const vdb::Int32Metadata&>(*m).value();
  return true;
}

bool metaFloat(const vdb::GridBase& g, const char* key, float& out) {
  const auto m = g[key];
  if (!m) return false;
  if (m->typeName() == vdb::FloatMetadata::staticTypeName())
    out = static_cast<const vdb::FloatMetadata&>(*m).value();
  else if (m->typeName() == vdb::DoubleMetadata::staticTypeName())
    out = float(static_cast<const vdb::DoubleMetadata&>(*m).value());
  else
    return false;
  return true;
}

// An open file and the name of the float grid that was asked for.
struct OpenGrid {
  std::unique_ptr<vdb::io::File> file;
  std::string name;
  vdb::GridBase::Ptr meta;  // metadata and transform, no tree
};

OpenGrid openGrid(const std::string& path, const std::string& grid) {
  initOnce();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "no such file");
  OpenGrid g;
  g.file = std::make_unique<vdb::io::File>(path);
  try {
    g.file->open();  // delayed loading: leaf buffers are read when first touched
  } catch (const vdb::Exception& e) {
    fail(path, std::string("not a readable OpenVDB file (") + e.what() + ")");
  }
  vdb::GridPtrVecPtr all;
  try {
    all = g.file->readAllGridMetadata();
  } catch (const vdb::Exception& e) {
    fail(path, std::string("cannot read grid metadata (") + e.what() + ")");
  }
  std::string listing;
  for (const auto& m : *all) listing += (listing.empty() ? "" : ", ") + m->getName() + " (" + m->valueType() + ")";
  if (listing.empty()) listing = "none";
  for (const auto& m : *all) {
    const bool isFloat = m->isType<vdb::FloatGrid>();
    if (grid.empty() ? isFloat : m->getName() == grid) {
      if (!isFloat) fail(path, "grid '" + grid + "' holds " + m->valueType() + " values, not float");
      g.name = m->getName();
      g.meta = m;
      break;
    }
  }
  if (!g.meta) {
    if (grid.empty()) fail(path, "no float grid in the file (grids: " + listing + ")");
    fail(path, "no grid named '" + grid + "' (grids: " + listing + ")");
  }
  if (!g.meta->transform().isLinear()) fail(path, "grid '" + g.name + "' has a non-linear transform");
  return g;
}

vdb::FloatGrid::Ptr readFloatGrid(OpenGrid& g, const std::string& path, const vdb::BBoxd* worldBox) {
  try {
    vdb::GridBase::Ptr base = worldBox ? g.file->readGrid(g.name, *worldBox) : g.file->readGrid(g.name);
    return vdb::gridPtrCast<vdb::FloatGrid>(base);
  } catch (const vdb::Exception& e) {
    fail(path, "cannot read grid '" + g.name + "' (" + e.what() + ")");
  }
}

// The world box whose node-centred index box (floor) is exactly [lo, hi).
vdb::BBoxd worldBoxOf(const vdb::math::Transform& xf, vdb::Coord lo, vdb::Coord hi) {
  const vdb::Vec3d a(lo.x() + 0.25, lo.y() + 0.25, lo.z() + 0.25);
  const vdb::Vec3d b(hi.x() - 0.75, hi.y() - 0.75, hi.z() - 0.75);
  return xf.indexToWorld(vdb::BBoxd(a, b));
}

// Where the volume sits in index space and how big it is, without voxels when possible.
struct Placement {
  Vec3i origin, dims{1, 1, 1};
  bool known = false;
};

Placement placementFromMetadata(const vdb::GridBase& meta) {
  Placement p;
  if (metaVec3i(meta, kOriginKey, p.origin) && metaVec3i(meta, kDimsKey, p.dims)) {
    p.known = true;
    return p;
  }
  // OpenVDB's own write statistics: the active voxel box, inclusive.
  Vec3i lo, hi;
  if (metaVec3i(meta, vdb::GridBase::META_FILE_BBOX_MIN, lo) && metaVec3i(meta, vdb::GridBase::META_FILE_BBOX_MAX, hi)) {
    p.known = true;
    if (hi.x >= lo.x && hi.y >= lo.y && hi.z >= lo.z) {
      p.origin = lo;
      p.dims = hi - lo + Vec3i{1, 1, 1};
    }
  }
  return p;
}

Placement placementFromTree(const vdb::FloatGrid& grid) {
  Placement p;
  p.known = true;
  const vdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
  if (!box.empty()) {
    p.origin = toVec(box.min());
    p.dims = toVec(box.dim());
  }
  return p;
}

Placement locate(OpenGrid& g, const std::string& path) {
  Placement p = placementFromMetadata(*g.meta);
  if (!p.known) p = placementFromTree(*readFloatGrid(g, path, nullptr));
  return p;
}

Vec3f spacingOf(const vdb::GridBase& meta) {
  const vdb::Vec3d s = meta.transform().voxelSize();
  return {float(s.x()), float(s.y()), float(s.z())};
}

int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

std::string number(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", double(v));
  return buf;
}

// True when a comes before b in z, then y, then x order.
bool earlierZyx(Vec3i a, Vec3i b) {
  if (a.z != b.z) return a.z < b.z;
  if (a.y != b.y) return a.y < b.y;
  return a.x < b.x;
}

// The value range of a grid's data voxels inside the volume (finite values of
// active voxels and of inactive ones that differ from the background), and
// its NaN / Inf voxels.
struct ValueScan {
  float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
  uint64_t nonFinite = 0;
  Vec3i firstNonFinite{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(), std::numeric_limits<int>::max()};
  bool any() const { return lo <= hi; }
  void add(float v, Vec3i p) {
    if (!std::isfinite(v)) {
      ++nonFinite;
      if (earlierZyx(p, firstNonFinite)) firstNonFinite = p;
      return;
    }
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void merge(const ValueScan& o) {
    lo = std::min(lo, o.lo);
    hi = std::max(hi, o.hi);
    nonFinite += o.nonFinite;
    if (earlierZyx(o.firstNonFinite, firstNonFinite)) firstNonFinite = o.firstNonFinite;
  }
};

ValueScan scanDataValues(const vdb::FloatGrid& grid, Vec3i origin, Vec3i dims) {
  const FloatTree& tree = grid.tree();
  const float bg = grid.background();
  const Bounds3i volume{{0, 0, 0}, dims};
  const auto isData = [bg](float v, bool active) { return active || !(v == bg); };  // NaN != bg: counted
  std::vector<const LeafT*> leaves;
  leaves.reserve(tree.leafCount());
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) leaves.push_back(leaf.getLeaf());
  ValueScan scan = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, leaves.size()), ValueScan{},
      [&](const tbb::blocked_range<size_t>& r, ValueScan acc) {
        for (size_t i = r.begin(); i < r.end(); ++i) {
          const LeafT& leaf = *leaves[i];
          for (vdb::Index n = 0; n < LeafT::SIZE; ++n) {
            const float v = leaf.getValue(n);
            if (!isData(v, leaf.isValueOn(n))) continue;
            const Vec3i p = toVec(leaf.offsetToGlobalCoord(n)) - origin;
            if (volume.contains(p)) acc.add(v, p);
          }
        }
        return acc;
      },
      [](ValueScan a, const ValueScan& b) {
        a.merge(b);
        return a;
      });
  // Tiles above the leaf level: one value for a whole block.
  auto tile = tree.cbeginValueAll();
  tile.setMaxDepth(FloatTree::ValueAllCIter::LEAF_DEPTH - 1);
  for (; tile; ++tile) {
    if (!isData(*tile, tile.isValueOn())) continue;
    vdb::CoordBBox b;
    tile.getBoundingBox(b);
    const Bounds3i box = Bounds3i{toVec(b.min()) - origin, toVec(b.max()) - origin + Vec3i{1, 1, 1}}.intersect(volume);
    if (!box.empty()) scan.add(*tile, box.lo);
    if (!box.empty() && !std::isfinite(*tile)) scan.nonFinite += uint64_t(box.volume()) - 1;
  }
  return scan;
}

}  // namespace

VdbGridInfo readVdbGridInfo(const std::string& path, const std::string& grid) {
  OpenGrid g = openGrid(path, grid);
  VdbGridInfo out;
  out.grid = g.name;
  out.volume.name = std::filesystem::path(path).filename().string() + ":" + g.name;
  out.volume.spacing = spacingOf(*g.meta);

  Placement place = placementFromMetadata(*g.meta);
  float lo = 0, hi = 0;
  int format = 1;
  const bool volfarmRange = metaFloat(*g.meta, kMinKey, lo) && metaFloat(*g.meta, kMaxKey, hi);
  const bool currentFormat = metaInt(*g.meta, kFormatKey, format) && format >= kFormat;
  out.fromMetadata = place.known && volfarmRange && currentFormat;
  if (volfarmRange && !currentFormat)
    out.warnings.push_back(path + ": written by an older farm-convert; its value range is read from the voxels "
                                  "(convert it again to load faster)");

  vdb::FloatGrid::Ptr tree;
  if (!out.fromMetadata) {
    tree = readFloatGrid(g, path, nullptr);
    if (!place.known) place = placementFromTree(*tree);
  } else {
    // Only the background is needed: read the topology, no leaf buffers
    // (a one-voxel clip box at the origin).
    const vdb::Coord o = toCoord(place.origin);
    const vdb::BBoxd box = worldBoxOf(g.meta->transform(), o, o.offsetBy(1));
    tree = readFloatGrid(g, path, &box);
  }
  out.origin = place.origin;
  out.volume.dims = place.dims;
  const float bg = tree->background();
  if (!std::isfinite(bg)) fail(path, "grid '" + g.name + "' has a non-finite background value");
  out.volume.background = bg;
  if (out.fromMetadata) {
    out.volume.valueMin = lo;
    out.volume.valueMax = hi;
  } else {
    const ValueScan scan = scanDataValues(*tree, place.origin, place.dims);
    out.volume.valueMin = scan.any() ? scan.lo : bg;
    out.volume.valueMax = scan.any() ? scan.hi : bg;
    out.nonFiniteVoxels = scan.nonFinite;
    out.firstNonFinite = scan.firstNonFinite;
    if (scan.nonFinite > 0)
      out.warnings.push_back(path + ": " + std::to_string(scan.nonFinite) + " NaN/Inf voxel" +
                             (scan.nonFinite == 1 ? "" : "s") + " (the first at " +
                             (scan.firstNonFinite + place.origin).toString() + ", VDB index) read as the background " +
                             number(bg) + " and stay out of the value range");
  }
  // farm-convert's own lossless files keep zeros as the background on purpose (they are data).
  if (!out.fromMetadata && bg >= out.volume.valueMin && bg <= out.volume.valueMax &&
      out.volume.valueMin < out.volume.valueMax)
    out.warnings.push_back(path + ": the background " + number(bg) + " lies inside the value range [" +
                           number(out.volume.valueMin) + ", " + number(out.volume.valueMax) +
                           "], so inactive space reads as that value and the transfer function classifies it "
                           "(farm-convert --threshold makes it empty)");
  return out;
}

VolumeInfo readVdbInfo(const std::string& path, const std::string& grid) {
  return readVdbGridInfo(path, grid).volume;
}

std::shared_ptr<BrickVolume> loadVdb(const std::string& path, const std::string& grid, const Bounds3i& region,
                                     const VolumeInfo& info) {
  OpenGrid g = openGrid(path, grid);
  const Placement place = locate(g, path);
  auto volume = std::make_shared<BrickVolume>(info, region);
  const Bounds3i r = volume->loaded();
  if (r.empty()) {
    volume->finalize();
    return volume;
  }
  const vdb::Coord lo = toCoord(place.origin + r.lo), hi = toCoord(place.origin + r.hi);
  const vdb::BBoxd box = worldBoxOf(g.meta->transform(), lo, hi);
  const vdb::FloatGrid::Ptr fg = readFloatGrid(g, path, &box);
  const FloatTree& tree = fg->tree();
  const float bg = fg->background();
  const vdb::CoordBBox want(lo, hi.offsetBy(-1));

  // Voxels of leaf nodes; inactive ones too when they differ from the
  // background (e.g. a level set's interior), as an accessor would read them.
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    if (!want.hasOverlap(leaf->getNodeBoundingBox())) continue;
    for (vdb::Index n = 0; n < LeafT::SIZE; ++n) {
      const float v = leaf->getValue(n);
      if (v == bg) continue;
      const Vec3i p = toVec(leaf->offsetToGlobalCoord(n)) - place.origin;
      if (r.contains(p)) volume->setVoxel(p, v);
    }
  }
  // Tiles: constant blocks above the leaf level.
  auto tile = tree.cbeginValueAll();
  tile.setMaxDepth(FloatTree::ValueAllCIter::LEAF_DEPTH - 1);
  for (; tile; ++tile) {
    const float v = *tile;
    if (v == bg) continue;
    vdb::CoordBBox b;
    tile.getBoundingBox(b);
    b.intersect(want);
    if (b.empty()) continue;
    for (int z = b.min().z(); z <= b.max().z(); ++z)
      for (int y = b.min().y(); y <= b.max().y(); ++y)
        for (int x = b.min().x(); x <= b.max().x(); ++x) volume->setVoxel(Vec3i{x, y, z} - place.origin, v);
  }
  volume->finalize();
  return volume;
}

std::vector<BrickWeight> vdbBrickOccupancy(const std::string& path, const std::string& grid,
                                           const VolumeInfo& info) {
  OpenGrid g = openGrid(path, grid);
  const Placement place = locate(g, path);
  const vdb::FloatGrid::Ptr fg = readFloatGrid(g, path, nullptr);  // delayed load: masks only are touched
  const FloatTree& tree = fg->tree();
  const Vec3i bgrid = info.brickGrid();
  const Bounds3i volumeBox = info.voxelBounds();
  const auto brickKey = [&](Vec3i b) { return (int64_t(b.z) * bgrid.y + b.y) * bgrid.x + b.x; };
  const auto brickOf = [](Vec3i p) {
    return Vec3i{floorDiv(p.x, kBrickSize), floorDiv(p.y, kBrickSize), floorDiv(p.z, kBrickSize)};
  };
  std::map<int64_t, std::pair<Vec3i, uint64_t>> counts;
  const auto add = [&](Vec3i brick, uint64_t n) {
    auto& e = counts[brickKey(brick)];
    e.first = brick;
    e.second += n;
  };

  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    if (leaf->isEmpty()) continue;
    const Vec3i lo = toVec(leaf->origin()) - place.origin;
    const Bounds3i leafBox{lo, lo + Vec3i{kBrickSize, kBrickSize, kBrickSize}};
    const bool aligned = lo.x % kBrickSize == 0 && lo.y % kBrickSize == 0 && lo.z % kBrickSize == 0;
    if (aligned && leafBox.intersect(volumeBox) == leafBox) {
      add(brickOf(lo), leaf->onVoxelCount());  // the common case: one leaf is one brick
      continue;
    }
    // Misaligned or cut by the volume's edge: count voxel by voxel from the mask.
    for (auto on = leaf->getValueMask().beginOn(); on; ++on) {
      const Vec3i p = toVec(leaf->offsetToGlobalCoord(on.pos())) - place.origin;
      if (volumeBox.contains(p)) add(brickOf(p), 1);
    }
  }
  auto tile = tree.cbeginValueOn();
  tile.setMaxDepth(FloatTree::ValueOnCIter::LEAF_DEPTH - 1);
  for (; tile; ++tile) {
    vdb::CoordBBox cb;
    tile.getBoundingBox(cb);
    const Bounds3i b = Bounds3i{toVec(cb.min()) - place.origin, toVec(cb.max()) - place.origin + Vec3i{1, 1, 1}}
                           .intersect(volumeBox);
    if (b.empty()) continue;
    const Vec3i b0 = brickOf(b.lo), b1 = brickOf(b.hi - Vec3i{1, 1, 1});
    for (int z = b0.z; z <= b1.z; ++z)
      for (int y = b0.y; y <= b1.y; ++y)
        for (int x = b0.x; x <= b1.x; ++x) {
          const Vec3i bl{x * kBrickSize, y * kBrickSize, z * kBrickSize};
          const Bounds3i overlap = b.intersect({bl, bl + Vec3i{kBrickSize, kBrickSize, kBrickSize}});
          add({x, y, z}, uint64_t(overlap.volume()));
        }
  }

  std::vector<BrickWeight> out;
  out.reserve(counts.size());
  for (const auto& [key, e] : counts) out.push_back({e.first, uint32_t(e.second)});
  return out;
}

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
    fail(path, std::string("write failed (") + e.what() + ")");
  }
  stats.fileBytes = fs::file_size(target, ec);
  return stats;
}

}  // namespace farm
