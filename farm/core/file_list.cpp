#include "farm/core/file_list.h"

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

namespace farm {

bool naturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit((unsigned char)a[i]) && std::isdigit((unsigned char)b[j])) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit((unsigned char)a[i2])) ++i2;
      while (j2 < b.size() && std::isdigit((unsigned char)b[j2])) ++j2;
      const unsigned long long x = std::stoull(a.substr(i, i2 - i)), y = std::stoull(b.substr(j, j2 - j));
      if (x != y) return x < y;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

std::vector<std::string> expandFileList(const std::string& spec, const std::string& baseDir) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= spec.size()) {
    size_t end = spec.find(';', start);
    if (end == std::string::npos) end = spec.size();
    std::string entry = spec.substr(start, end - start);
    start = end + 1;
    if (entry.empty()) continue;
    std::filesystem::path p(entry);
    if (p.is_relative() && !baseDir.empty()) p = std::filesystem::path(baseDir) / p;
    const std::string pattern = p.lexically_normal().string();
    if (pattern.find_first_of("*?[") != std::string::npos) {
      glob_t g{};
      const int rc = glob(pattern.c_str(), 0, nullptr, &g);
      std::vector<std::string> matches;
      for (size_t i = 0; rc == 0 && i < g.gl_pathc; ++i) matches.emplace_back(g.gl_pathv[i]);
      globfree(&g);
      if (matches.empty()) throw std::runtime_error("no file matches " + pattern);
      std::sort(matches.begin(), matches.end(), naturalLess);
      out.insert(out.end(), matches.begin(), matches.end());
    } else {
      if (!std::filesystem::is_regular_file(pattern)) throw std::runtime_error("no such file: " + pattern);
      out.push_back(pattern);
    }
  }
  if (out.empty()) throw std::runtime_error("no file given");
  return out;
}

}  // namespace farm
