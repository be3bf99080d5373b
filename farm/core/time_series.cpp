#include "farm/core/time_series.h"

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

namespace farm {

bool naturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  const auto digit = [](char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; };
  while (i < a.size() && j < b.size()) {
    if (digit(a[i]) && digit(b[j])) {
      size_t ie = i, je = j;
      while (ie < a.size() && digit(a[ie])) ++ie;
      while (je < b.size() && digit(b[je])) ++je;
      // Compare by value: skip leading zeros, then length, then digits.
      size_t ia = i, jb = j;
      while (ia + 1 < ie && a[ia] == '0') ++ia;
      while (jb + 1 < je && b[jb] == '0') ++jb;
      if (ie - ia != je - jb) return ie - ia < je - jb;
      const int c = a.compare(ia, ie - ia, b, jb, je - jb);
      if (c != 0) return c < 0;
      if (ie - i != je - j) return ie - i < je - j;  // "007" after "7": a stable tie-break
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return {};
  return s.substr(a, s.find_last_not_of(" \t\r\n") - a + 1);
}

std::vector<std::string> globSorted(const std::string& pattern) {
  glob_t g{};
  const int rc = glob(pattern.c_str(), 0, nullptr, &g);
  std::vector<std::string> out;
  if (rc == 0)
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  globfree(&g);
  if (rc != 0 && rc != GLOB_NOMATCH) throw std::runtime_error(pattern + ": glob failed");
  std::sort(out.begin(), out.end(), naturalLess);
  return out;
}

}  // namespace

std::vector<std::string> splitTimeSeries(const std::string& spec) {
  std::vector<std::string> items;
  size_t start = 0;
  while (start <= spec.size()) {
    const size_t end = std::min(spec.find(';', start), spec.size());
    const std::string item = trim(spec.substr(start, end - start));
    start = end + 1;
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

std::vector<std::string> expandTimeSeries(const std::string& spec, const std::string& baseDir) {
  std::vector<std::string> files;
  for (const std::string& item : splitTimeSeries(spec)) {
    std::filesystem::path p(item);
    if (p.is_relative() && !baseDir.empty()) p = std::filesystem::path(baseDir) / p;
    const std::string full = p.string();
    if (item.find_first_of("*?[") != std::string::npos) {
      const std::vector<std::string> matches = globSorted(full);
      if (matches.empty()) throw std::runtime_error("time series: no file matches '" + full + "'");
      files.insert(files.end(), matches.begin(), matches.end());
    } else {
      if (!std::filesystem::exists(full)) throw std::runtime_error("time series: " + full + ": no such file");
      files.push_back(full);
    }
  }
  if (files.empty()) throw std::runtime_error("time series: empty specification '" + spec + "'");
  return files;
}

}  // namespace farm
