// A list of files from one attribute: a path, a glob pattern, or several of
// them separated by ';'. Relative entries are relative to baseDir. The result
// is sorted naturally (step2 before step10), so time steps come in order.
#pragma once

#include <string>
#include <vector>

namespace farm {

// Throws std::runtime_error naming the entry that matches no file.
std::vector<std::string> expandFileList(const std::string& spec, const std::string& baseDir);

// a < b with digit runs compared as numbers.
bool naturalLess(const std::string& a, const std::string& b);

}  // namespace farm
