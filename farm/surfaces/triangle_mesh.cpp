#include "farm/surfaces/triangle_mesh.h"

#include <cmath>
#include <limits>

namespace farm {

namespace {

Bounds3f emptyBounds() {
  const float inf = std::numeric_limits<float>::infinity();
  return {{inf, inf, inf}, {-inf, -inf, -inf}};
}
void grow(Bounds3f& b, Vec3f p) {
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = std::min(b.lo[a], p[a]);
    b.hi[a] = std::max(b.hi[a], p[a]);
  }
}
bool finite(Vec3f p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

}  // namespace

Bounds3f TriangleMesh::bounds() const {
  Bounds3f b = emptyBounds();
  for (const auto& t : triangles)
    for (uint32_t i : t) grow(b, positions[i]);
  return b;
}

size_t TriangleMesh::memoryBytes() const {
  return positions.size() * sizeof(Vec3f) + normals.size() * sizeof(Vec3f) + triangles.size() * sizeof(triangles[0]);
}

std::string TriangleMesh::problem() const {
  for (size_t i = 0; i < positions.size(); ++i)
    if (!finite(positions[i])) return "vertex " + std::to_string(i) + " is not finite: " + positions[i].toString();
  if (!normals.empty() && normals.size() != positions.size())
    return std::to_string(normals.size()) + " normals for " + std::to_string(positions.size()) + " vertices";
  for (size_t i = 0; i < normals.size(); ++i)
    if (!finite(normals[i])) return "normal " + std::to_string(i) + " is not finite: " + normals[i].toString();
  for (size_t t = 0; t < triangles.size(); ++t)
    for (uint32_t i : triangles[t])
      if (i >= positions.size())
        return "triangle " + std::to_string(t) + " names vertex " + std::to_string(i) + " of " +
               std::to_string(positions.size());
  return "";
}

Bounds3f TubeSet::bounds() const {
  Bounds3f b = emptyBounds();
  for (const auto& [a, c] : segments) {
    grow(b, a);
    grow(b, c);
  }
  if (!segments.empty()) {
    b.lo = b.lo - Vec3f{radius, radius, radius};
    b.hi = b.hi + Vec3f{radius, radius, radius};
  }
  return b;
}

TubeSet boxOutline(const Bounds3f& box, float radius) {
  TubeSet t;
  t.radius = radius;
  auto corner = [&](int i) {
    return Vec3f{(i & 1) ? box.hi.x : box.lo.x, (i & 2) ? box.hi.y : box.lo.y, (i & 4) ? box.hi.z : box.lo.z};
  };
  // Corners i and i | bit differ along one axis: those are the edges.
  for (int i = 0; i < 8; ++i)
    for (int bit = 1; bit < 8; bit <<= 1)
      if (!(i & bit)) t.segments.emplace_back(corner(i), corner(i | bit));
  return t;
}

}  // namespace farm
