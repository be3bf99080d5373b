// Inside farm/io: what the translation units of the .vdb reader and writer
// share (vdb_info.cpp: opening a grid and describing it; vdb_leaf_reader.cpp:
// reading leaf values; vdb_loader.cpp: bricks from leaves; vdb_writer.cpp).
// It includes OpenVDB (one TU with it costs ~17 s, 640 MB): include it from
// those four files only; the rest of volfarm sees vdb_file.h.
#pragma once

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>

#include "farm/core/vec.h"
#include "farm/io/vdb_layout.h"

namespace farm::vdbfile {

namespace vdb = openvdb;
using FloatTree = vdb::FloatTree;
using LeafT = FloatTree::LeafNodeType;
using LeafMask = LeafT::NodeMaskType;

// The metadata farm-convert writes (vdb_file.h, writeVdb).
inline constexpr const char* kDimsKey = "volfarm:dims";
inline constexpr const char* kOriginKey = "volfarm:origin";
inline constexpr const char* kMinKey = "volfarm:value_min";
inline constexpr const char* kMaxKey = "volfarm:value_max";
inline constexpr const char* kThresholdKey = "volfarm:threshold";
inline constexpr const char* kFormatKey = "volfarm:format";
// 2: the value range is that of the data voxels and a threshold is the
// background. Files of format 1 (no key) have the range of all input voxels.
inline constexpr int kFormat = 2;

void initOnce();  // openvdb::initialize(), once per process

[[noreturn]] void fail(const std::string& path, const std::string& what);

// A library's message, fit to quote in ours (it may carry bytes of the file).
std::string quoted(const std::exception& e);

// OpenVDB's exceptions from deep inside a read (openvdb::Exception is no
// std::runtime_error; a corrupt leaf fails to decompress on a loading thread)
// as the std::runtime_error naming the file that vdb_file.h promises.
template <class F>
auto withFileErrors(const std::string& path, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const vdb::Exception& e) {
    fail(path, "not a valid OpenVDB file (" + quoted(e) + "; corrupt?)");
  }
}

inline Vec3i toVec(const vdb::Coord& c) { return {c.x(), c.y(), c.z()}; }
inline vdb::Coord toCoord(Vec3i v) { return vdb::Coord(v.x, v.y, v.z); }

bool metaVec3i(const vdb::GridBase& g, const char* key, Vec3i& out);
bool metaInt(const vdb::GridBase& g, const char* key, int& out);
bool metaFloat(const vdb::GridBase& g, const char* key, float& out);

// How OpenVDB reads leaf values: when first touched (delayed: for the
// topology alone, whose masks are all a caller touches), or all at once when
// a grid is read (eager: for a caller that reads values through OpenVDB).
// OpenVDB's delayed loading must never fail: a leaf whose values do not
// decompress is left half-loaded and crashes the tree's destructor.
enum class Loading { Delayed, Eager };

// An open file and the name of the float grid that was asked for.
struct OpenGrid {
  std::unique_ptr<vdb::io::File> file;
  std::string name;
  vdb::GridBase::Ptr meta;  // metadata and transform, no tree
  VdbLayout layout;         // as checked before OpenVDB read it
  // The grid's background, read by the layout check (no tree needed).
  std::optional<float> background() const;
};

// `grid` "" is the file's first float grid. The file's layout is checked
// (vdb_layout.h) before OpenVDB reads any of it.
OpenGrid openGrid(const std::string& path, const std::string& grid, Loading loading = Loading::Delayed);
vdb::FloatGrid::Ptr readFloatGrid(OpenGrid& g, const std::string& path);

// Where the volume sits in index space and how big it is, without voxels when possible.
struct Placement {
  Vec3i origin, dims{1, 1, 1};
  bool known = false;
};
// Both refuse (naming `path`) a box the bricks cannot index: an axis of no
// voxels or over 2^30, or one reaching outside 32-bit coordinates.
Placement placementFromMetadata(const vdb::GridBase& meta, const std::string& path);  // known = false: no box stored
Placement placementFromTree(const vdb::FloatGrid& grid, const std::string& path);
Placement locate(OpenGrid& g, const std::string& path);  // from metadata, else from the tree

Vec3f spacingOf(const vdb::GridBase& meta);
inline int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// True when a comes before b in z, then y, then x order.
inline bool earlierZyx(Vec3i a, Vec3i b) {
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

}  // namespace farm::vdbfile
