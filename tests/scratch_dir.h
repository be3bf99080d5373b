// A scratch folder that belongs to one test process. CTest runs every test as
// its own process, two at a time, and two checkouts' runs may share a machine:
// under a fixed name in /tmp one test overwrote or read another's files (a
// farm-recolor test once read the log of the test beside it).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace farmtest {

// /tmp/volfarm-test-<pid>, removed with everything in it when the process ends.
inline const std::filesystem::path& processScratchDir() {
  struct Owned {
    std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("volfarm-test-" + std::to_string(::getpid()));
    Owned() { std::filesystem::create_directories(dir); }
    ~Owned() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  };
  static const Owned owned;
  return owned.dir;
}

// The folder `name` in this process's scratch folder, made when missing.
inline std::filesystem::path scratchFolder(const std::string& name) {
  const std::filesystem::path d = processScratchDir() / name;
  std::filesystem::create_directories(d);
  return d;
}

// An empty folder `name` in this process's scratch folder.
inline std::filesystem::path freshScratchFolder(const std::string& name) {
  std::filesystem::remove_all(processScratchDir() / name);
  return scratchFolder(name);
}

}  // namespace farmtest
