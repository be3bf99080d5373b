#include "farm/core/version.h"

namespace farm {

const char* projectVersion() { return VOLFARM_PROJECT_VERSION; }

std::string versionString() {
  const std::string git = gitDescription();
  return git.empty() ? projectVersion() : std::string(projectVersion()) + " (git " + git + ")";
}

std::string versionLine(const std::string& program) { return program + " (volfarm) " + versionString(); }

}  // namespace farm
