// Paths confined to a root folder (the server's data root, docs/design.md
// "Datasets"): a path must be relative, must not step up with "..", and the
// file it names must resolve, symlinks followed, to a place inside the root.
#pragma once

#include <string>

namespace farm {

// "" when `path` is relative and has no ".." component; else why not.
std::string relativePathProblem(const std::string& path);

// "" when `file` (existing) resolves inside `root`; else why not (the place it
// resolves to is named, so a user sees which symlink leaves the root).
std::string outsideRootProblem(const std::string& file, const std::string& root);

}  // namespace farm
