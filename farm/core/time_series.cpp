#include "farm/core/time_series.h"

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <numeric>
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

// A name split at its runs of digits: text[0] digits[0] text[1] ... digits[n-1] text[n].
struct DigitRuns {
  std::vector<std::string> text, digits;
};

DigitRuns splitDigitRuns(const std::string& s) {
  DigitRuns r;
  r.text.emplace_back();
  for (size_t i = 0; i < s.size();) {
    if (std::isdigit(static_cast<unsigned char>(s[i]))) {
      size_t j = i;
      while (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
      r.digits.push_back(s.substr(i, j - i));
      r.text.emplace_back();
      i = j;
    } else {
      r.text.back() += s[i++];
    }
  }
  return r;
}

// "007" and "7" are the same number.
std::string withoutLeadingZeros(const std::string& d) {
  const size_t a = d.find_first_not_of('0');
  return a == std::string::npos ? "0" : d.substr(a);
}

}  // namespace

std::string NumberingGap::toString() const {
  std::string s = "numbered " + std::to_string(first) + " to " + std::to_string(last);
  if (stride != 1) s += " in steps of " + std::to_string(stride);
  s += ", without ";
  const int64_t more = missingCount - int64_t(missing.size());
  for (size_t i = 0; i < missing.size(); ++i) {
    const bool lastNamed = i + 1 == missing.size();
    if (i > 0) s += lastNamed && more == 0 ? " and " : ", ";
    s += missing[i];
  }
  if (more > 0) s += " and " + std::to_string(more) + " more";
  return s;
}

std::optional<NumberingGap> numberingGap(const std::vector<std::string>& files) {
  if (files.size() < 2) return std::nullopt;
  std::vector<DigitRuns> names;
  for (const std::string& f : files) names.push_back(splitDigitRuns(f));
  const DigitRuns& a = names.front();
  // One numbering: the same text around the digits, exactly one run of digits that varies.
  int varying = -1;
  for (const DigitRuns& n : names)
    if (n.text != a.text) return std::nullopt;
  for (size_t k = 0; k < a.digits.size(); ++k)
    for (const DigitRuns& n : names)
      if (withoutLeadingZeros(n.digits[k]) != withoutLeadingZeros(a.digits[k])) {
        if (varying >= 0 && varying != int(k)) return std::nullopt;
        varying = int(k);
      }
  if (varying < 0) return std::nullopt;
  const size_t width = a.digits[size_t(varying)].size();
  bool samePadding = true;
  std::vector<int64_t> numbers;
  for (const DigitRuns& n : names) {
    const std::string& d = n.digits[size_t(varying)];
    if (withoutLeadingZeros(d).size() > 18) return std::nullopt;  // not a step number
    numbers.push_back(std::stoll(d));
    samePadding = samePadding && d.size() == width;
  }
  std::sort(numbers.begin(), numbers.end());
  numbers.erase(std::unique(numbers.begin(), numbers.end()), numbers.end());
  if (numbers.size() < 2) return std::nullopt;
  NumberingGap gap;
  gap.first = numbers.front();
  gap.last = numbers.back();
  gap.stride = 0;
  for (int64_t n : numbers) gap.stride = std::gcd(gap.stride, n - gap.first);
  // The name of number v: the first file's name with v in place, padded like the files when they all are.
  const bool onlyNameVaries = [&] {
    for (size_t k = size_t(varying) + 1; k < a.text.size(); ++k)
      if (a.text[k].find('/') != std::string::npos) return false;
    return true;
  }();
  const auto nameOf = [&](int64_t v) {
    std::string digits = std::to_string(v);
    if (samePadding && digits.size() < width) digits.insert(0, width - digits.size(), '0');
    std::string s;
    for (size_t k = 0; k < a.text.size(); ++k) {
      s += a.text[k];
      if (k < a.digits.size()) s += int(k) == varying ? digits : a.digits[k];
    }
    return onlyNameVaries ? std::filesystem::path(s).filename().string() : s;
  };
  constexpr size_t kNamed = 3;
  for (size_t i = 1; i < numbers.size(); ++i) {
    const int64_t absent = (numbers[i] - numbers[i - 1]) / gap.stride - 1;
    for (int64_t v = numbers[i - 1] + gap.stride; v < numbers[i] && gap.missing.size() < kNamed; v += gap.stride)
      gap.missing.push_back(nameOf(v));
    gap.missingCount += absent;
  }
  if (gap.missingCount == 0) return std::nullopt;
  return gap;
}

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

std::vector<std::string> expandTimeSeries(const std::string& spec, const std::string& baseDir,
                                          std::vector<std::string>* warnings) {
  std::vector<std::string> files;
  for (const std::string& item : splitTimeSeries(spec)) {
    std::filesystem::path p(item);
    if (p.is_relative() && !baseDir.empty()) p = std::filesystem::path(baseDir) / p;
    const std::string full = p.string();
    if (item.find_first_of("*?[") != std::string::npos) {
      const std::vector<std::string> matches = globSorted(full);
      if (matches.empty()) throw std::runtime_error("time series: no file matches '" + full + "'");
      if (warnings)
        if (const std::optional<NumberingGap> gap = numberingGap(matches))
          warnings->push_back("time series: '" + item + "' matches " + std::to_string(matches.size()) + " files " +
                              gap->toString() + "; they become time steps " + std::to_string(files.size()) +
                              " to " + std::to_string(files.size() + matches.size() - 1));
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
