// Command-line pieces shared by the benchmarks.
#pragma once

#include <mpi.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace bench {

struct FrameSize {
  int w, h;
};

// "1024x1024,1920x1080" -> the sizes; malformed items are skipped.
inline std::vector<FrameSize> parseSizes(const std::string& text) {
  std::vector<FrameSize> sizes;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    FrameSize s{};
    if (std::sscanf(item.c_str(), "%dx%d", &s.w, &s.h) == 2) sizes.push_back(s);
  }
  return sizes;
}

// "1gbit", "500mbit", "10gbit" (tc's units) in bits a second.
inline double parseBitRate(const std::string& text) {
  size_t used = 0;
  const double value = std::stod(text, &used);
  const std::string unit = text.substr(used);
  const double scale = unit.rfind("gbit", 0) == 0 ? 1e9 : unit.rfind("mbit", 0) == 0 ? 1e6 : unit.rfind("kbit", 0) == 0 ? 1e3 : 1;
  return value * scale;
}

// Parses the arguments of an MPI benchmark. On --help or a bad argument
// world rank 0 prints, every rank finalises MPI, and the exit code to return
// from main comes back.
inline std::optional<int> parseOrFinalize(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    const int rc = rank == 0 ? app.exit(e) : (e.get_exit_code() ? 2 : 0);
    MPI_Finalize();
    return rc;
  }
  return std::nullopt;
}

}  // namespace bench
