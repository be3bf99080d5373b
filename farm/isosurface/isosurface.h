// Isosurfaces of a loaded brick volume, extracted with OpenVDB's
// volume-to-mesh (uniform, adaptivity 0: quads split into two triangles).
//
// Only the cells whose eight corners are loaded are trusted: polygons with a
// vertex outside [loaded.lo, loaded.hi - 1] are dropped, so the surface is
// open at the faces of the loaded region (and of the volume, like ParaView's
// Contour) instead of closing on the background beyond them. Each vertex's
// normal is the gradient of the trilinear interpolant of its own cell.
// Both depend only on the voxels of a vertex's cell, so a renderer whose
// loaded region reaches kIsosurfaceGhostVoxels beyond its box extracts,
// inside its box, exactly the triangles a single renderer of the whole volume
// does (tests/surfaces/isosurface_test.cpp).
//
// This header does not include OpenVDB: isosurface.cpp is the one translation
// unit of farm_isosurface that does (~17 s and 640 MB to compile).
#pragma once

#include <vector>

#include "farm/surfaces/triangle_mesh.h"
#include "farm/volume/brick_volume.h"

namespace farm {

// A polygon that meets a box has its vertices in cells at most two cells away
// from the box; their corners reach one voxel further.
constexpr int kIsosurfaceGhostVoxels = 3;

// One mesh per value (data units), positions and normals in world space.
std::vector<TriangleMesh> extractIsosurfaces(const BrickVolume& volume, const std::vector<float>& values);

}  // namespace farm
