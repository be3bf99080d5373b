// Opening a .vdb grid and describing it: the helpers every part of the
// reader shares (vdb_grid.h), the volume's description (readVdbGridInfo) and
// its brick occupancy, from metadata and topology.
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>

#include "farm/core/bounded_text.h"
#include "farm/io/vdb_file.h"
#include "farm/io/vdb_grid.h"

namespace farm {
namespace vdbfile {

void initOnce() {
  static std::once_flag once;
  std::call_once(once, [] { vdb::initialize(); });
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

std::string quoted(const std::exception& e) { return boundedText(e.what(), 200); }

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

std::optional<float> OpenGrid::background() const {
  for (const VdbLayoutGrid& l : layout.grids)
    if (l.walked && l.name == name) return l.background;
  return std::nullopt;
}

OpenGrid openGrid(const std::string& path, const std::string& grid, Loading loading) {
  initOnce();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "no such file");
  // The header, every grid's descriptor, metadata and transform, and the
  // grid's topology, against the file's size, before OpenVDB reads any of it.
  OpenGrid g;
  g.layout = checkVdbFileLayout(path, grid, false);
  g.file = std::make_unique<vdb::io::File>(path);
  // No private copy of the file first (OpenVDB copies files under 500 MB to
  // TMPDIR for delayed loading): a load reads what it needs before it returns.
  g.file->setCopyMaxBytes(0);
  try {
    g.file->open(loading == Loading::Delayed);
  } catch (const vdb::Exception& e) {
    fail(path, "not a readable OpenVDB file (" + quoted(e) + ")");
  }
  vdb::GridPtrVecPtr all;
  try {
    all = g.file->readAllGridMetadata();
  } catch (const vdb::Exception& e) {
    fail(path, "cannot read grid metadata (" + quoted(e) + ")");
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

vdb::FloatGrid::Ptr readFloatGrid(OpenGrid& g, const std::string& path) {
  try {
    return vdb::gridPtrCast<vdb::FloatGrid>(g.file->readGrid(g.name));
  } catch (const vdb::Exception& e) {
    fail(path, "cannot read grid '" + g.name + "' (" + quoted(e) + ")");
  }
}

namespace {

// A placement's numbers come from the file: the box must be one the bricks'
// int index arithmetic can hold: each axis 1 to 2^30 voxels, the box inside
// int32 coordinates, and its voxels (as floats) under 2^62 bytes.
Placement checkedPlacement(Vec3i origin, const int64_t lo[3], const int64_t hi[3], const std::string& path,
                           const char* from) {
  constexpr int64_t kMaxAxis = int64_t(1) << 30;
  const auto fits = [](int64_t v) { return v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max(); };
  for (int a = 0; a < 3; ++a) {
    const int64_t n = hi[a] - lo[a];
    if (n <= 0 || n > kMaxAxis || !fits(lo[a]) || !fits(hi[a]))
      fail(path, std::string("the volume's ") + from + " gives an impossible box: origin " + origin.toString() +
                     ", " + std::to_string(hi[0] - lo[0]) + " x " + std::to_string(hi[1] - lo[1]) + " x " +
                     std::to_string(hi[2] - lo[2]) + " voxels (each axis must have 1 to 2^30 voxels, inside "
                     "32-bit coordinates)");
  }
  Placement p;
  p.known = true;
  p.origin = origin;
  p.dims = {int(hi[0] - lo[0]), int(hi[1] - lo[1]), int(hi[2] - lo[2])};
  // x * y <= 2^60 fits; their voxels as floats must stay under 2^62 bytes.
  const int64_t xy = int64_t(p.dims.x) * p.dims.y;
  if (xy > (int64_t(1) << 60) / p.dims.z)
    fail(path, "the volume's " + std::string(from) + " gives " + p.dims.toString() +
                   " voxels: too large, their floats do not fit in 2^62 bytes");
  return p;
}

// The box [lo, hi] with hi inclusive, as OpenVDB's statistics and trees give it.
Placement placementOfInclusiveBox(Vec3i lo, Vec3i hi, const std::string& path, const char* from) {
  const int64_t l[3] = {lo.x, lo.y, lo.z}, h[3] = {int64_t(hi.x) + 1, int64_t(hi.y) + 1, int64_t(hi.z) + 1};
  return checkedPlacement(lo, l, h, path, from);
}

}  // namespace

Placement placementFromMetadata(const vdb::GridBase& meta, const std::string& path) {
  Vec3i origin, dims;
  if (metaVec3i(meta, kOriginKey, origin) && metaVec3i(meta, kDimsKey, dims)) {
    const int64_t lo[3] = {origin.x, origin.y, origin.z};
    const int64_t hi[3] = {lo[0] + dims.x, lo[1] + dims.y, lo[2] + dims.z};
    return checkedPlacement(origin, lo, hi, path, "metadata (volfarm:origin, volfarm:dims)");
  }
  // OpenVDB's own write statistics: the active voxel box, inclusive.
  Vec3i lo, hi;
  if (metaVec3i(meta, vdb::GridBase::META_FILE_BBOX_MIN, lo) && metaVec3i(meta, vdb::GridBase::META_FILE_BBOX_MAX, hi)) {
    if (hi.x >= lo.x && hi.y >= lo.y && hi.z >= lo.z)
      return placementOfInclusiveBox(lo, hi, path, "active box (file_bbox_min, file_bbox_max)");
    Placement empty;  // no active voxels: one background voxel
    empty.known = true;
    return empty;
  }
  return {};
}

Placement placementFromTree(const vdb::FloatGrid& grid, const std::string& path) {
  const vdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
  if (box.empty()) {
    Placement empty;
    empty.known = true;
    return empty;
  }
  return placementOfInclusiveBox(toVec(box.min()), toVec(box.max()), path, "active voxels");
}

Placement locate(OpenGrid& g, const std::string& path) {
  Placement p = placementFromMetadata(*g.meta, path);
  if (!p.known) p = placementFromTree(*readFloatGrid(g, path), path);
  return p;
}

Vec3f spacingOf(const vdb::GridBase& meta) {
  const vdb::Vec3d s = meta.transform().voxelSize();
  return {float(s.x()), float(s.y()), float(s.z())};
}

}  // namespace vdbfile

using namespace vdbfile;

namespace {

std::string number(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", double(v));
  return buf;
}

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

VdbGridInfo gridInfoOf(const std::string& path, const std::string& grid) {
  OpenGrid g = openGrid(path, grid, Loading::Eager);  // the value scan reads every value
  VdbGridInfo out;
  out.grid = g.name;
  out.volume.name = std::filesystem::path(path).filename().string() + ":" + g.name;
  out.volume.spacing = spacingOf(*g.meta);

  Placement place = placementFromMetadata(*g.meta, path);
  float lo = 0, hi = 0;
  int format = 1;
  const bool volfarmRange = metaFloat(*g.meta, kMinKey, lo) && metaFloat(*g.meta, kMaxKey, hi);
  const bool currentFormat = metaInt(*g.meta, kFormatKey, format) && format >= kFormat;
  out.fromMetadata = place.known && volfarmRange && currentFormat;
  if (volfarmRange && !currentFormat)
    out.warnings.push_back(path + ": written by an older farm-convert; its value range is read from the voxels "
                                  "(convert it again to load faster)");

  vdb::FloatGrid::Ptr tree;
  std::optional<float> background = g.background();  // what the layout check read: no tree needed
  if (!out.fromMetadata || !background) {
    checkVdbFileLayout(path, g.name, true);  // OpenVDB reads the values with the sizes they claim
    tree = readFloatGrid(g, path);
    if (!place.known) place = placementFromTree(*tree, path);
    background = tree->background();
  }
  out.origin = place.origin;
  out.volume.dims = place.dims;
  const float bg = *background;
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

std::vector<BrickWeight> brickOccupancyOf(const std::string& path, const std::string& grid,
                                          const VolumeInfo& info) {
  OpenGrid g = openGrid(path, grid);
  const Placement place = locate(g, path);
  const vdb::FloatGrid::Ptr fg = readFloatGrid(g, path);  // delayed load: masks only are touched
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

}  // namespace

VdbGridInfo readVdbGridInfo(const std::string& path, const std::string& grid) {
  return withFileErrors(path, [&] { return gridInfoOf(path, grid); });
}

VolumeInfo readVdbInfo(const std::string& path, const std::string& grid) {
  return readVdbGridInfo(path, grid).volume;
}

std::vector<BrickWeight> vdbBrickOccupancy(const std::string& path, const std::string& grid,
                                           const VolumeInfo& info) {
  return withFileErrors(path, [&] { return brickOccupancyOf(path, grid, info); });
}

}  // namespace farm
