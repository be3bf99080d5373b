// A time series is one file per time step, named by a single path, a glob
// pattern, or a ';'-separated list of paths and patterns.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace farm {

// Expands `spec` into the files of the time steps, in order: each list item in
// the order given, each pattern's matches in natural order (step2 before
// step10). Relative paths are taken relative to `baseDir`. Throws
// std::runtime_error when an item matches nothing or a path does not exist.
// A pattern whose matches skip a number (step_0, step_1, step_3) adds one
// line to `warnings` (when given) that names the missing files.
std::vector<std::string> expandTimeSeries(const std::string& spec, const std::string& baseDir,
                                          std::vector<std::string>* warnings = nullptr);

// A gap in the numbering of a time series' files: they differ in exactly one
// run of digits, whose numbers step by their greatest common difference
// (1 for step_0, step_1, step_3; 10 for t00, t10, t30), and some numbers
// between the first and the last have no file.
struct NumberingGap {
  int64_t first = 0, last = 0, stride = 1;
  int64_t missingCount = 0;
  std::vector<std::string> missing;  // the first few missing file names (without folder when only the name varies)
  // "numbered 0 to 3, without step_2.vdb" (", step_5.vdb and 3 more")
  std::string toString() const;
};

// The gap in the numbering of `files`, if any; none when there is no gap or
// when the names follow no single numbering.
std::optional<NumberingGap> numberingGap(const std::vector<std::string>& files);

// The items of `spec` (split at ';', trimmed, empty ones dropped), unexpanded.
std::vector<std::string> splitTimeSeries(const std::string& spec);

// "Natural" less-than: runs of digits compare by value.
bool naturalLess(const std::string& a, const std::string& b);

}  // namespace farm
