#include "client/explorer_location.h"

#include <filesystem>
#include <system_error>

namespace fs = std::filesystem;

namespace client {

std::string defaultExplorerDir() {
  std::error_code ec;
  const fs::path program = fs::read_symlink("/proc/self/exe", ec);  // Linux: the running program
  const fs::path relative = VOLFARM_EXPLORER_RELATIVE;               // e.g. ../share/volfarm/explorer
  if (ec) return relative.string();
  return (program.parent_path() / relative).lexically_normal().string();
}

}  // namespace client
