#include "farm/isosurface/isosurface.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include "farm/scene/scene_coordinates.h"

namespace farm {

namespace {

namespace vdb = openvdb;

// The loaded voxels of the volume as a FloatGrid in index space (identity
// transform): every stored brick becomes the VDB leaf at the same place.
vdb::FloatGrid::Ptr gridOf(const BrickVolume& v) {
  static std::once_flag once;
  std::call_once(once, [] { vdb::initialize(); });
  const VolumeInfo& info = v.info();
  vdb::FloatGrid::Ptr grid = vdb::FloatGrid::create(info.background);
  vdb::FloatGrid::Accessor acc = grid->getAccessor();
  const Bounds3i& loaded = v.loaded();
  const Vec3i g = v.brickGrid();
  for (int bz = 0; bz < g.z; ++bz)
    for (int by = 0; by < g.y; ++by)
      for (int bx = 0; bx < g.x; ++bx) {
        const int32_t id = v.brickId(bx, by, bz);
        if (id < 0) continue;
        const Vec3i o{bx * kBrickSize, by * kBrickSize, bz * kBrickSize};
        const Bounds3i box = Bounds3i{o, o + Vec3i{kBrickSize, kBrickSize, kBrickSize}}.intersect(loaded);
        if (box.empty()) continue;
        const float* d = v.brickData(id);
        auto* leaf = acc.touchLeaf(vdb::Coord(o.x, o.y, o.z));
        for (int z = box.lo.z; z < box.hi.z; ++z)
          for (int y = box.lo.y; y < box.hi.y; ++y)
            for (int x = box.lo.x; x < box.hi.x; ++x)
              leaf->setValueOn(vdb::Coord(x, y, z), d[((z - o.z) * kPaddedSize + (y - o.y)) * kPaddedSize + (x - o.x)]);
      }
  return grid;
}

// Gradient of the trilinear interpolant of cell c at p (index space).
Vec3f cellGradient(vdb::FloatGrid::ConstAccessor& acc, Vec3i c, Vec3f p) {
  float v[2][2][2];
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) v[k][j][i] = acc.getValue(vdb::Coord(c.x + i, c.y + j, c.z + k));
  const float fx = p.x - float(c.x), fy = p.y - float(c.y), fz = p.z - float(c.z);
  auto lerp1 = [](float a, float b, float t) { return a + (b - a) * t; };
  const float gx = lerp1(lerp1(v[0][0][1] - v[0][0][0], v[0][1][1] - v[0][1][0], fy),
                         lerp1(v[1][0][1] - v[1][0][0], v[1][1][1] - v[1][1][0], fy), fz);
  const float gy = lerp1(lerp1(v[0][1][0] - v[0][0][0], v[0][1][1] - v[0][0][1], fx),
                         lerp1(v[1][1][0] - v[1][0][0], v[1][1][1] - v[1][0][1], fx), fz);
  const float gz = lerp1(lerp1(v[1][0][0] - v[0][0][0], v[1][0][1] - v[0][0][1], fx),
                         lerp1(v[1][1][0] - v[0][1][0], v[1][1][1] - v[0][1][1], fx), fy);
  return {gx, gy, gz};
}

}  // namespace

std::vector<TriangleMesh> extractIsosurfaces(const BrickVolume& volume, const std::vector<float>& values) {
  std::vector<TriangleMesh> out(values.size());
  const Bounds3i& loaded = volume.loaded();
  const Vec3i ext = loaded.extent();
  if (values.empty() || ext.x < 2 || ext.y < 2 || ext.z < 2) return out;  // no whole cell
  // A value no voxel reaches and no voxel passes cannot be crossed: no grid for it.
  float vmin = std::numeric_limits<float>::infinity(), vmax = -vmin;
  bool unstored = false;
  const Vec3i g = volume.brickGrid();
  for (int bz = 0; bz < g.z; ++bz)
    for (int by = 0; by < g.y; ++by)
      for (int bx = 0; bx < g.x; ++bx) {
        const int32_t id = volume.brickId(bx, by, bz);
        if (id < 0) unstored = true;
        else vmin = std::min(vmin, volume.brickMin(id)), vmax = std::max(vmax, volume.brickMax(id));
      }
  if (unstored) vmin = std::min(vmin, volume.info().background), vmax = std::max(vmax, volume.info().background);
  bool crossed = false;
  for (float v : values) crossed = crossed || (v >= vmin && v <= vmax && vmin < vmax);
  if (!crossed) return out;
  const vdb::FloatGrid::Ptr grid = gridOf(volume);
  vdb::FloatGrid::ConstAccessor acc = grid->getConstAccessor();
  const IndexToWorld toWorld = IndexToWorld::of(volume.info());
  // Vertices of trusted cells: all eight corners loaded.
  const Vec3f lo = toFloat(loaded.lo), hi = toFloat(loaded.hi - Vec3i{1, 1, 1});
  auto trusted = [&](const vdb::Vec3s& p) {
    return p.x() >= lo.x && p.y() >= lo.y && p.z() >= lo.z && p.x() <= hi.x && p.y() <= hi.y && p.z() <= hi.z;
  };
  for (size_t s = 0; s < values.size(); ++s) {
    std::vector<vdb::Vec3s> points;
    std::vector<vdb::Vec4I> quads;
    vdb::tools::volumeToMesh(*grid, points, quads, double(values[s]));
    TriangleMesh& m = out[s];
    std::vector<uint32_t> remap(points.size(), UINT32_MAX);
    auto vertex = [&](uint32_t i) {
      if (remap[i] == UINT32_MAX) {
        remap[i] = uint32_t(m.positions.size());
        const Vec3f p{points[i].x(), points[i].y(), points[i].z()};
        // The vertex's own cell: floor, kept inside the trusted cells at their upper faces.
        Vec3i c{int(std::floor(p.x)), int(std::floor(p.y)), int(std::floor(p.z))};
        c = max(loaded.lo, min(c, loaded.hi - Vec3i{2, 2, 2}));
        m.positions.push_back(toWorld.point(p));
        m.normals.push_back(normalize(toWorld.normal(cellGradient(acc, c, p))));
      }
      return remap[i];
    };
    for (const vdb::Vec4I& q : quads) {
      if (!trusted(points[q[0]]) || !trusted(points[q[1]]) || !trusted(points[q[2]])) continue;
      const bool isQuad = q[3] != vdb::util::INVALID_IDX;
      if (isQuad && !trusted(points[q[3]])) continue;
      const uint32_t a = vertex(q[0]), b = vertex(q[1]), c = vertex(q[2]);
      m.triangles.push_back({a, b, c});
      if (isQuad) m.triangles.push_back({a, c, vertex(q[3])});
    }
  }
  return out;
}

}  // namespace farm
