// The three coordinate systems a job may place things in (scene_spec.h), and
// the conversions to the index space the ray caster marches in and to the
// world space of cameras and surfaces.
//
//   index: voxel (i, j, k) at (i, j, k); the volume is [0, dims - 1]
//   world: index * spacing, centred at the origin (VolumeInfo::worldBounds)
//   unit:  [0, 1]^3 over the volume's box: index / (dims - 1)
//
// All three share their axes; only scales and origins differ. A plane's normal
// transforms with the inverse scale, so it is converted apart from points.
#pragma once

#include "farm/core/vec.h"
#include "farm/job/scene_spec.h"
#include "farm/volume/brick_volume.h"

namespace farm {

// Affine map between index and world space of one volume.
struct IndexToWorld {
  Vec3f worldLo;  // world position of voxel (0, 0, 0)
  Vec3f spacing;

  static IndexToWorld of(const VolumeInfo& info) { return {info.worldBounds().lo, info.spacing}; }
  Vec3f point(Vec3f index) const { return worldLo + index * spacing; }
  Vec3f toIndex(Vec3f world) const { return (world - worldLo) / spacing; }
  // A world-space normal of an index-space normal (not normalised).
  Vec3f normal(Vec3f indexNormal) const { return indexNormal / spacing; }
  Vec3f indexNormal(Vec3f worldNormal) const { return worldNormal * spacing; }
};

// Size of one unit step per axis: dims - 1, at least 1 (a flat axis).
Vec3f unitScale(const VolumeInfo& info);

Vec3f toIndexPoint(Vec3f p, SceneCoordinates from, const VolumeInfo& info);
Vec3f toIndexNormal(Vec3f n, SceneCoordinates from, const VolumeInfo& info);

}  // namespace farm
