// Wavefront OBJ: v, vn and f are read; texture coordinates, groups, smoothing
// groups, materials, lines and points are passed over; free-form geometry and
// unknown statements are refused.
#include <cstdint>
#include <map>
#include <set>

#include "farm/surfaces/mesh_file.h"
#include "farm/surfaces/mesh_text.h"

namespace farm {

namespace {

struct Corner {
  int64_t v = 0, n = 0;  // 1-based after resolving, 0: none
};

struct Face {
  std::vector<Corner> corners;
  int line = 0;
};

}  // namespace

TriangleMesh readObj(const std::string& text, const std::string& name) {
  static const std::set<std::string> passedOver = {"vt", "vp", "l", "p", "o", "g", "s", "usemtl", "mtllib"};
  static const std::set<std::string> freeForm = {"cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm",
                                                 "trim", "hole", "scrv", "sp", "end", "con", "mg"};
  std::vector<Vec3f> positions, normals;
  std::vector<Face> faces;
  int lineNo = 0;
  auto fail = [&](const std::string& msg) -> void { throw MeshFileError(name + ":" + std::to_string(lineNo) + ": " + msg); };
  auto vec3 = [&](const std::vector<std::string>& t, const char* what) {
    if (t.size() < 4) fail(std::string(what) + " needs three coordinates");
    double c[3];
    for (int i = 0; i < 3; ++i) {
      const std::string err = meshtext::number(t[size_t(i) + 1], c[i]);
      if (!err.empty()) fail(std::string(what) + " coordinate " + err);
    }
    return Vec3f{float(c[0]), float(c[1]), float(c[2])};
  };
  // An OBJ index: 1-based, or negative relative to the elements read so far.
  auto index = [&](const std::string& s, size_t count, const char* what) -> int64_t {
    double v = 0;
    const std::string err = meshtext::number(s, v);
    if (!err.empty() || v != std::floor(v)) fail(std::string(what) + " index '" + s + "' is not a whole number");
    const int64_t i = int64_t(v);
    if (i == 0) fail(std::string(what) + " index 0: OBJ indices start at 1");
    if (i < 0) {
      if (-i > int64_t(count)) fail(std::string(what) + " index " + s + " reaches before the first " + what);
      return int64_t(count) + i + 1;
    }
    return i;  // checked against the final count below (forward references)
  };

  for (const std::string& raw : meshtext::lines(text)) {
    ++lineNo;
    std::string line = raw.substr(0, raw.find('#'));
    const std::vector<std::string> t = meshtext::tokens(line);
    if (t.empty()) continue;
    const std::string& k = t[0];
    if (k == "v") {
      if (t.size() > 8) fail("v has " + std::to_string(t.size() - 1) + " numbers (x y z [w] or x y z r g b)");
      positions.push_back(vec3(t, "vertex"));
    } else if (k == "vn") {
      normals.push_back(vec3(t, "normal"));
    } else if (k == "f") {
      if (t.size() < 4) fail("a face needs at least three vertices, this one has " + std::to_string(t.size() - 1));
      Face f;
      f.line = lineNo;
      for (size_t i = 1; i < t.size(); ++i) {
        const std::string& c = t[i];
        const size_t s1 = c.find('/');
        Corner corner;
        corner.v = index(c.substr(0, s1), positions.size(), "vertex");
        if (s1 != std::string::npos) {
          const size_t s2 = c.find('/', s1 + 1);
          if (s2 != std::string::npos && s2 + 1 < c.size()) corner.n = index(c.substr(s2 + 1), normals.size(), "normal");
        }
        f.corners.push_back(corner);
      }
      faces.push_back(std::move(f));
    } else if (freeForm.count(k)) {
      fail("free-form geometry ('" + k + "') is not supported: export triangles or polygons");
    } else if (!passedOver.count(k)) {
      fail("unknown statement '" + k + "'");
    }
  }
  lineNo = 0;
  if (faces.empty()) throw MeshFileError(name + ": no faces (f) in the file");

  // Normals only when every corner has one; then each (vertex, normal) pair is one mesh vertex.
  bool allNormals = true;
  for (const Face& f : faces)
    for (const Corner& c : f.corners) allNormals = allNormals && c.n != 0;
  TriangleMesh mesh;
  std::map<std::pair<int64_t, int64_t>, uint32_t> pairIndex;
  if (!allNormals) mesh.positions = positions;
  for (const Face& f : faces) {
    lineNo = f.line;
    std::vector<uint32_t> ids;
    for (const Corner& c : f.corners) {
      if (c.v > int64_t(positions.size()))
        fail("vertex index " + std::to_string(c.v) + " but the file has " + std::to_string(positions.size()) + " vertices");
      if (allNormals && c.n > int64_t(normals.size()))
        fail("normal index " + std::to_string(c.n) + " but the file has " + std::to_string(normals.size()) + " normals");
      if (!allNormals) {
        ids.push_back(uint32_t(c.v - 1));
        continue;
      }
      auto [it, added] = pairIndex.try_emplace({c.v, c.n}, uint32_t(mesh.positions.size()));
      if (added) {
        mesh.positions.push_back(positions[size_t(c.v - 1)]);
        mesh.normals.push_back(normals[size_t(c.n - 1)]);
      }
      ids.push_back(it->second);
    }
    for (size_t i = 1; i + 1 < ids.size(); ++i) mesh.triangles.push_back({ids[0], ids[i], ids[i + 1]});
  }
  for (Vec3f& n : mesh.normals) n = normalize(n);
  return mesh;
}

}  // namespace farm
