// OpenVDB files: the volume's description, clipped loading into a brick pool,
// brick occupancy for work balancing, and writing imported volumes.
// This header does not include OpenVDB (one TU with it costs ~17 s, 640 MB):
// OpenVDB lives in vdb_grid.h and the four files that include it: vdb_info.cpp
// (this description, occupancy), vdb_leaf_reader.cpp (leaf values from the
// file), vdb_loader.cpp (bricks from leaves), vdb_writer.cpp.
//
// Index convention: a volume's voxel p (0 <= p < dims) is the VDB voxel
// origin + p. `origin` is "volfarm:origin" when farm-convert wrote the file,
// else the minimum of the grid's active voxel bounding box.
//
// Errors are std::runtime_error messages that start with the file name, one
// short line: a file cut short, a foreign file or a corrupt one is refused by
// a check of its layout (vdb_layout.h) before OpenVDB reads it.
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
  // NaN and +-Inf voxels of the volume (they read as the background and never
  // enter the value range); the first in z, y, x order (volume indices).
  uint64_t nonFiniteVoxels = 0;
  Vec3i firstNonFinite;
  // What a user should know about the file, one sentence each (farm-render
  // logs them once, on rank 0): non-finite voxels, a background inside the
  // value range (inactive space is then classified, not empty), an old file.
  std::vector<std::string> warnings;
};

// `grid` "" means the first float grid of the file. Reads no voxels when the
// file has current volfarm metadata (farm-convert output); otherwise it reads
// the grid once for the value range (and the bounding box when OpenVDB's
// file_bbox stats are missing).
//
// The value range is that of the data voxels inside the volume: active voxels
// and inactive ones that differ from the background (a level set's interior),
// finite values only. The background is not part of it: when it lies outside
// the range, inactive space is empty in every render (VolumeInfo); when it lies
// inside (a foreign file, e.g. a fog volume with active zeros), inactive space
// reads as that value and the transfer function classifies it.
VdbGridInfo readVdbGridInfo(const std::string& path, const std::string& grid);
VolumeInfo readVdbInfo(const std::string& path, const std::string& grid);

// Loads only the voxels inside `region` (voxel indices relative to the
// origin; clipped to the volume) into a BrickVolume(info, region), finalized.
// Leaf blocks outside the region are not read from the file.
std::shared_ptr<BrickVolume> loadVdb(const std::string& path, const std::string& grid, const Bounds3i& region,
                                     const VolumeInfo& info);

// How loadVdb reads a grid's leaf values: straight from the mapped file, in
// parallel (the common case), or through OpenVDB's own reader (file formats
// before OpenVDB 3.0, instanced grids), which reads the whole grid at once.
enum class VdbLeafReading { Direct, OpenVdb };
VdbLeafReading vdbLeafReading(const std::string& path, const std::string& grid);

// Occupied bricks (kBrickSize^3, relative to the origin) with their active
// voxel counts, from the tree's topology (value masks) alone; sorted by brick
// z, then y, then x. Correct when leaves and bricks do not align.
std::vector<BrickWeight> vdbBrickOccupancy(const std::string& path, const std::string& grid,
                                           const VolumeInfo& info);

struct VdbWriteStats {
  uint64_t activeVoxels = 0;
  uint64_t totalVoxels = 0;
  uint64_t nonFiniteVoxels = 0;  // NaN / Inf inputs (or beyond float range), written as background
  Vec3i firstNonFinite;          // the first of them in z, y, x order
  float valueMin = 0, valueMax = 0;  // over the data voxels (see below)
  float background = 0;
  uint64_t fileBytes = 0;
};

// Writes `v` as one FloatGrid named `gridName` ("density" when empty), voxel
// (0,0,0) at VDB index (0,0,0), transform = scale by v.spacing.
// The sparsity rule, without a threshold (threshold = -infinity): background
// 0, a voxel is active iff its value is finite and != 0; lossless (zeros read
// as 0 and are data: the value range includes them when there are any).
// With a threshold T: background T, a voxel is active iff it is finite and
// > T; the value range is that of the active voxels, so the background lies
// below it and everything at or below T is empty space in every render.
// NaN and Inf voxels become inactive (they read as the background) either way.
// Metadata: volfarm:dims, volfarm:origin (vec3i), volfarm:value_min,
// volfarm:value_max (float, range of the data voxels), volfarm:threshold,
// volfarm:format (2: this rule; files without it get their range recomputed).
// Atomic: written to a temporary file in the same folder, then renamed; on
// failure nothing is left under `path`.
VdbWriteStats writeVdb(const std::string& path, const DenseVolume& v, float threshold,
                       const std::string& gridName);

}  // namespace farm
