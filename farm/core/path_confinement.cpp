#include "farm/core/path_confinement.h"

#include <filesystem>

namespace farm {

namespace fs = std::filesystem;

std::string relativePathProblem(const std::string& path) {
  const fs::path p(path);
  if (p.is_absolute() || (!path.empty() && path[0] == '~'))
    return "'" + path + "' is absolute: name datasets relative to the data root";
  for (const fs::path& part : p)
    if (part == "..") return "'" + path + "' steps out with '..': name datasets inside the data root";
  return "";
}

std::string outsideRootProblem(const std::string& file, const std::string& root) {
  std::error_code ec;
  const fs::path real = fs::canonical(file, ec);
  if (ec) return "'" + file + "' cannot be resolved: " + ec.message();
  const fs::path realRoot = fs::canonical(root, ec);
  if (ec) return "the data root '" + root + "' cannot be resolved: " + ec.message();
  // Inside means: the root's components are a prefix of the file's.
  auto f = real.begin();
  for (auto r = realRoot.begin(); r != realRoot.end(); ++r, ++f)
    if (f == real.end() || *f != *r)
      return "'" + file + "' resolves to " + real.string() + ", outside the data root (a symlink leaves it)";
  return "";
}

}  // namespace farm
