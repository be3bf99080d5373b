// The three coordinate systems a job may place things in (scene_spec.h), and
// the conversions to the index space the ray caster marches in and to the
// world space of cameras and surfaces.
//
//   index: voxel (i, j, k)'s centre at (i, j, k)
//   world: the cameras' space: index * spacing, the voxel centres centred at the origin
//   unit:  index / (dims - 1): 0 and 1 are the first and the last voxel centres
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
  Vec3f worldLo;  // world position of voxel (0, 0, 0)'s centre
  Vec3f spacing;

  // The voxel centres are centred at the origin, whatever extent the volume
  // is given around them (vertex- or cell-centred).
  static IndexToWorld of(const VolumeInfo& info) {
    return {toFloat(info.dims - Vec3i{1, 1, 1}) * info.spacing * -0.5f, info.spacing};
  }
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
