// The version of volfarm a program or an output was made by: the project
// version (CMakeLists.txt) and, for a build from a git checkout, the git
// description of the tree at build time ("" for a build from a tarball). Every
// tool's --version prints it; render statistics, sample manifests, videos and
// the scheduler's job rows record it. The git description lives in one small
// generated translation unit (cmake/GitDescription.cmake), so that a new
// commit relinks the programs and rebuilds nothing else.
#pragma once

#include <string>

namespace farm {

const char* projectVersion();  // e.g. "0.1.0"
const char* gitDescription();  // e.g. "d0fbd25-dirty"; "" without git

// "0.1.0 (git d0fbd25-dirty)", or "0.1.0" without git.
std::string versionString();

// GNU style, the first line of `PROGRAM --version` (help2man reads it):
// "farm-render (volfarm) 0.1.0 (git d0fbd25-dirty)".
std::string versionLine(const std::string& program);

}  // namespace farm
