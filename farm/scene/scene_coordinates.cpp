#include "farm/scene/scene_coordinates.h"

#include <algorithm>

namespace farm {

Vec3f unitScale(const VolumeInfo& info) {
  return {float(std::max(1, info.dims.x - 1)), float(std::max(1, info.dims.y - 1)), float(std::max(1, info.dims.z - 1))};
}

Vec3f toIndexPoint(Vec3f p, SceneCoordinates from, const VolumeInfo& info) {
  switch (from) {
    case SceneCoordinates::Index: return p;
    case SceneCoordinates::World: return IndexToWorld::of(info).toIndex(p);
    case SceneCoordinates::Unit: return p * unitScale(info);
  }
  return p;
}

// Points map as x_i = A x + b with A diagonal; a normal n of a plane n.x = c
// maps to A^-1 n.
Vec3f toIndexNormal(Vec3f n, SceneCoordinates from, const VolumeInfo& info) {
  switch (from) {
    case SceneCoordinates::Index: return n;
    case SceneCoordinates::World: return IndexToWorld::of(info).indexNormal(n);
    case SceneCoordinates::Unit: return n / unitScale(info);
  }
  return n;
}

}  // namespace farm
