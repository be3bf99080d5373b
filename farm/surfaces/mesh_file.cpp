#include "farm/surfaces/mesh_file.h"

#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace farm {

TriangleMesh readMeshFile(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".obj" && ext != ".ply") throw MeshFileError(path + ": not a mesh file (known: .obj, .ply)");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw MeshFileError(path + ": no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MeshFileError(path + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ext == ".obj" ? readObj(ss.str(), path) : readPly(ss.str(), path);
}

}  // namespace farm
