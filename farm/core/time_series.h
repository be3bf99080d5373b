// A time series is one file per time step, named by a single path, a glob
// pattern, or a ';'-separated list of paths and patterns.
#pragma once

#include <string>
#include <vector>

namespace farm {

// Expands `spec` into the files of the time steps, in order: each list item in
// the order given, each pattern's matches in natural order (step2 before
// step10). Relative paths are taken relative to `baseDir`. Throws
// std::runtime_error when an item matches nothing or a path does not exist.
std::vector<std::string> expandTimeSeries(const std::string& spec, const std::string& baseDir);

// The items of `spec` (split at ';', trimmed, empty ones dropped), unexpanded.
std::vector<std::string> splitTimeSeries(const std::string& spec);

// "Natural" less-than: runs of digits compare by value.
bool naturalLess(const std::string& a, const std::string& b);

}  // namespace farm
