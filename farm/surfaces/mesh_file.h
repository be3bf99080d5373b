// Triangle meshes from files: Wavefront OBJ and PLY (ascii and binary
// little-endian). Strict: a bad file is refused with where and what, never
// half read. NaN or infinite coordinates, indices of vertices that do not
// exist, faces of fewer than three vertices, truncated data and files
// without a face are errors. Polygons are split into triangle fans.
//
// Errors name the file and the line ("wing.obj:12: ...") or, in binary PLY,
// the element ("wing.ply: face 3 of 100: ...").
#pragma once

#include <stdexcept>
#include <string>

#include "farm/surfaces/triangle_mesh.h"

namespace farm {

class MeshFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// By extension (.obj, .ply; any case).
TriangleMesh readMeshFile(const std::string& path);

// `name` stands for the file in error messages.
TriangleMesh readObj(const std::string& text, const std::string& name);
TriangleMesh readPly(const std::string& bytes, const std::string& name);

}  // namespace farm
