// OBJ and PLY readers: good files give the mesh they describe; every bad file
// is refused with its name, where (line, or element in binary PLY) and what.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "farm/surfaces/mesh_file.h"
#include "tests/scratch_dir.h"

using namespace farm;
namespace fs = std::filesystem;

namespace {

std::string meshData(const std::string& name) { return std::string(VOLFARM_TEST_DATA) + "/meshes/" + name; }

// The error message readMeshFile gives for a file (or "" when it is accepted).
std::string errorOf(const std::string& path) {
  try {
    readMeshFile(path);
  } catch (const MeshFileError& e) {
    return e.what();
  }
  return "";
}

double area(const TriangleMesh& m) {
  double a = 0;
  for (const auto& t : m.triangles)
    a += 0.5 * length(cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]));
  return a;
}

// A binary little-endian PLY of a square (two triangles as one quad) with normals.
std::string binaryPly(float firstX = 0, uint32_t faceIndex = 3, size_t cut = 0) {
  std::string h =
      "ply\nformat binary_little_endian 1.0\ncomment written by the test\n"
      "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\nproperty double quality\n"
      "element face 1\nproperty list uchar uint vertex_indices\nend_header\n";
  std::string body;
  const float v[4][3] = {{firstX, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& p : v) {
    const float rec[6] = {p[0], p[1], p[2], 0, 0, 2};
    body.append(reinterpret_cast<const char*>(rec), sizeof rec);
    const double q = 0.5;
    body.append(reinterpret_cast<const char*>(&q), sizeof q);
  }
  body += char(4);
  const uint32_t ids[4] = {0, 1, 2, faceIndex};
  body.append(reinterpret_cast<const char*>(ids), sizeof ids);
  if (cut) body.resize(body.size() - cut);
  return h + body;
}

fs::path scratch(const std::string& name, const std::string& bytes) {
  const fs::path p = farmtest::processScratchDir() / name;
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

}  // namespace

TEST(MeshFile, ObjCubeQuadsBecomeTrianglesWithTheirFaceNormals) {
  const TriangleMesh m = readMeshFile(meshData("cube.obj"));
  EXPECT_EQ(m.triangles.size(), 12u);
  // Each (vertex, normal) pair is a vertex: 6 faces x 4 corners.
  EXPECT_EQ(m.positions.size(), 24u);
  ASSERT_EQ(m.normals.size(), m.positions.size());
  EXPECT_NEAR(area(m), 6.0, 1e-6);
  EXPECT_EQ(m.problem(), "");
  const Bounds3f b = m.bounds();
  EXPECT_EQ(b.lo.x, 0);
  EXPECT_EQ(b.hi.z, 1);
  // Every normal is a unit axis vector pointing out of the face it belongs to.
  for (const auto& t : m.triangles) {
    const Vec3f c = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0f;
    EXPECT_GT(dot(m.normals[t[0]], c - Vec3f{0.5f, 0.5f, 0.5f}), 0.1f);
    EXPECT_NEAR(length(m.normals[t[0]]), 1.0f, 1e-6f);
  }
}

TEST(MeshFile, ObjRelativeIndicesWithoutNormals) {
  const TriangleMesh m = readMeshFile(meshData("tetra-relative.obj"));
  EXPECT_EQ(m.triangles.size(), 4u);
  EXPECT_EQ(m.positions.size(), 4u);
  EXPECT_TRUE(m.normals.empty());
  EXPECT_NEAR(area(m), 1.5 + std::sqrt(3.0) / 2, 1e-6);
}

TEST(MeshFile, AsciiPlyWithExtraPropertiesAndElements) {
  const TriangleMesh m = readMeshFile(meshData("tetra.ply"));
  EXPECT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.triangles.size(), 3u);  // a triangle and a quad fan
  EXPECT_TRUE(m.normals.empty());
  EXPECT_EQ(m.problem(), "");
}

TEST(MeshFile, BinaryLittleEndianPly) {
  const TriangleMesh m = readMeshFile(scratch("square.ply", binaryPly()).string());
  ASSERT_EQ(m.positions.size(), 4u);
  ASSERT_EQ(m.triangles.size(), 2u);
  ASSERT_EQ(m.normals.size(), 4u);
  EXPECT_NEAR(area(m), 1.0, 1e-6);
  EXPECT_EQ(m.normals[2].z, 1.0f);  // normalised
  EXPECT_EQ(m.positions[2].x, 1.0f);
}

TEST(MeshFile, BadBinaryPlyNamesTheElement) {
  const float nan = std::nanf("");
  std::string e = errorOf(scratch("nan.ply", binaryPly(nan)).string());
  EXPECT_NE(e.find("nan.ply: vertex 0 of 4: vertex 0 is not finite"), std::string::npos) << e;
  e = errorOf(scratch("index.ply", binaryPly(0, 9)).string());
  EXPECT_NE(e.find("face 0 of 1: face 0 names vertex 9 of 4"), std::string::npos) << e;
  e = errorOf(scratch("cut.ply", binaryPly(0, 3, 2)).string());
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
}

TEST(MeshFile, EveryBadFileIsRefusedWithWhereAndWhat) {
  const std::pair<const char*, const char*> cases[] = {
      {"nan-vertex.obj", "nan-vertex.obj:2: vertex coordinate 'nan' is not a finite number"},
      {"bad-index.obj", "bad-index.obj:4: vertex index 4 but the file has 3 vertices"},
      {"zero-index.obj", "zero-index.obj:4: vertex index 0: OBJ indices start at 1"},
      {"two-vertex-face.obj", "two-vertex-face.obj:3: a face needs at least three vertices, this one has 2"},
      {"no-faces.obj", "no-faces.obj: no faces"},
      {"freeform.obj", "freeform.obj:2: free-form geometry ('cstype') is not supported"},
      {"unknown-statement.obj", "unknown-statement.obj:2: unknown statement 'vertex'"},
      {"before-first.obj", "before-first.obj:4: vertex index -5 reaches before the first vertex"},
      {"inf-vertex.ply", "inf-vertex.ply:11: y: 'inf' is not a finite number"},
      {"bad-index.ply", "bad-index.ply:13: face 0 names vertex 3 of 3"},
      {"big-endian.ply", "big-endian.ply:2: binary_big_endian PLY is not supported"},
      {"truncated.ply", "truncated.ply:11: the file ends before vertex 2 of 3 (truncated)"},
      {"missing-z.ply", "missing-z.ply:3: the vertex element needs scalar properties x, y and z"},
      {"not-ply.ply", "not-ply.ply:1: not a PLY file"},
  };
  for (const auto& [file, expected] : cases) {
    const std::string e = errorOf(meshData(std::string("bad/") + file));
    EXPECT_NE(e.find(expected), std::string::npos) << file << ": got \"" << e << "\"";
  }
  int files = 0;
  for (const auto& entry : fs::directory_iterator(meshData("bad"))) files += entry.is_regular_file();
  EXPECT_EQ(files, int(std::size(cases))) << "every file under tests/data/meshes/bad has a case here";
}

TEST(MeshFile, MissingFileAndUnknownExtension) {
  EXPECT_NE(errorOf(meshData("does-not-exist.obj")).find("does-not-exist.obj: no such file"), std::string::npos);
  EXPECT_NE(errorOf(meshData("cube.stl")).find("not a mesh file (known: .obj, .ply)"), std::string::npos);
}

TEST(MeshFile, ProblemNamesNonFiniteVerticesAndBadIndices) {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  EXPECT_EQ(m.problem(), "");
  m.triangles.push_back({0, 1, 3});
  EXPECT_NE(m.problem().find("triangle 1 names vertex 3 of 3"), std::string::npos);
  m.triangles.pop_back();
  m.positions[1].y = std::numeric_limits<float>::infinity();
  EXPECT_NE(m.problem().find("vertex 1 is not finite"), std::string::npos);
}

TEST(TubeSet, BoxOutlineHasTwelveEdgesOfTheBox) {
  const TubeSet t = boxOutline({{-1, -2, -3}, {1, 2, 3}}, 0.1f);
  ASSERT_EQ(t.segments.size(), 12u);
  double total = 0;
  for (const auto& [a, b] : t.segments) total += length(b - a);
  EXPECT_NEAR(total, 4 * (2 + 4 + 6), 1e-5);
  const Bounds3f b = t.bounds();
  EXPECT_NEAR(b.lo.x, -1.1f, 1e-6f);
  EXPECT_NEAR(b.hi.z, 3.1f, 1e-6f);
}
