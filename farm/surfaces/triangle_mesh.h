// Surface geometry as plain values: an indexed triangle mesh and a set of
// round tubes (the outline). Producers (mesh files, isosurfaces, the
// outline) make them; SurfaceScene (surface_scene.h) traces them.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"

namespace farm {

struct TriangleMesh {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;  // one per position, or empty (then the face normal is used)
  std::vector<std::array<uint32_t, 3>> triangles;

  bool empty() const { return triangles.empty(); }
  Bounds3f bounds() const;
  size_t memoryBytes() const;
  // Every position transformed by p -> f(p) (normals by n -> g(n), then normalised).
  template <class PointMap, class NormalMap>
  void transform(PointMap f, NormalMap g) {
    for (Vec3f& p : positions) p = f(p);
    for (Vec3f& n : normals) n = normalize(g(n));
  }
  // Empty when every position and normal is finite and every index is in range.
  std::string problem() const;
};

// Round tubes of one radius between point pairs, with round caps.
struct TubeSet {
  std::vector<std::pair<Vec3f, Vec3f>> segments;
  float radius = 0;

  bool empty() const { return segments.empty(); }
  Bounds3f bounds() const;  // including the radius
};

// The 12 edges of a box.
TubeSet boxOutline(const Bounds3f& box, float radius);

}  // namespace farm
