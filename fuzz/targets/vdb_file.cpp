// The .vdb reader (farm/io/vdb_file.h, behind the layout check of
// farm/io/vdb_layout.cpp) on arbitrary bytes as a file: the grid's
// description, then a load of all its bricks when the volume is small (a
// large one is refused before loading by farm-render's memory check, not
// here). OpenVDB itself is not instrumented; what is fuzzed is that nothing it
// is handed makes it allocate a length read from the file, run for long, or
// leave a message unbounded. Bad input may be refused with a
// std::runtime_error naming the file, never crash.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "farm/core/bounded_text.h"
#include "farm/io/vdb_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // A file of this process's own in memory (OpenVDB reads paths).
  static const std::string path = "/dev/shm/volfarm-fuzz-vdb-" + std::to_string(::getpid()) + ".vdb";
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  } else {
    return 0;
  }
  try {
    const farm::VdbGridInfo info = farm::readVdbGridInfo(path, "");
    if (info.volume.dims.volume() <= 96 * 96 * 96)
      (void)farm::loadVdb(path, "", info.volume.voxelBounds(), info.volume);
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    if (msg.size() > farm::kMaxMessageBytes) __builtin_trap();  // every refusal is one short line
  }
  return 0;
}
