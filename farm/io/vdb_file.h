// OpenVDB files: the volume's description, clipped loading into a brick pool,
// brick occupancy for work balancing, and writing imported volumes.
// This header does not include OpenVDB (one TU with it costs ~17 s, 640 MB):
// everything OpenVDB lives in vdb_file.cpp.
//
// Index convention: a volume's voxel p (0 <= p < dims) is the VDB voxel
// origin + p. `origin` is "volfarm:origin" when farm-convert wrote the file,
// else the minimum of the grid's active voxel bounding box.
//
// Errors are std::runtime_error messages that start with the file name.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "farm/io/brick_weight.h"
#include "farm/io/dense_volume.h"
#include "farm/volume/brick_volume.h"

namespace farm {

struct VdbGridInfo {
  VolumeInfo volume;
  Vec3i origin;       // VDB index of the volume's voxel (0, 0, 0)
  std::string grid;   // the grid's name in the file (resolved when "" was asked for)
  bool fromMetadata;  // dims, origin and value range came from volfarm metadata (no voxels read)
};

// `grid` "" means the first float grid of the file. Reads no voxels when the
// file has volfarm metadata (farm-convert output); otherwise it loads the grid
// once for the value range (and the bounding box when OpenVDB's file_bbox
// stats are missing).
VdbGridInfo readVdbGridInfo(const std::string& path, const std::string& grid);
VolumeInfo readVdbInfo(const std::string& path, const std::string& grid);

// Loads only the voxels inside `region` (voxel indices relative to the
// origin; clipped to the volume) into a BrickVolume(info, region), finalized.
// Leaf blocks outside the region are not read from the file.
std::shared_ptr<BrickVolume> loadVdb(const std::string& path, const std::string& grid, const Bounds3i& region,
                                     const VolumeInfo& info);

// Occupied bricks (kBrickSize^3, relative to the origin) with their active
// voxel counts, from the tree's topology (value masks) alone; sorted by brick
// z, then y, then x. Correct when leaves and bricks do not align.
std::vector<BrickWeight> vdbBrickOccupancy(const std::string& path, const std::string& grid,
                                           const VolumeInfo& info);

struct VdbWriteStats {
  uint64_t activeVoxels = 0;
  uint64_t totalVoxels = 0;
  uint64_t nonFiniteVoxels = 0;  // NaN / Inf inputs, written as background
  float valueMin = 0, valueMax = 0;  // over the finite input values
  uint64_t fileBytes = 0;
};

// Writes `v` as one FloatGrid named `gridName` ("density" when empty), voxel
// (0,0,0) at VDB index (0,0,0), transform = scale by v.spacing.
// The sparsity rule: background is 0, and a voxel is stored (active) iff its
// value is finite, != 0 and > threshold; every other voxel reads as 0. So
// threshold = -infinity is lossless, and for data whose empty space is at or
// below T, --threshold T drops it (values <= T become 0).
// Metadata: volfarm:dims, volfarm:origin (vec3i), volfarm:value_min,
// volfarm:value_max (float, range of the finite input), volfarm:threshold.
// Atomic: written to a temporary file in the same folder, then renamed; on
// failure nothing is left under `path`.
VdbWriteStats writeVdb(const std::string& path, const DenseVolume& v, float threshold,
                       const std::string& gridName);

}  // namespace farm
