// The NRRD reader (farm/io/nrrd_reader.cpp) on arbitrary bytes as an attached
// .nrrd file: the header parse, then the voxels in every encoding (raw, gzip,
// ascii). A header that names a detached data file is parsed only. Bad input
// may be refused with a std::runtime_error naming the file, never crash.
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "farm/io/nrrd_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const farm::NrrdLayout layout = farm::parseNrrdHeader(data, size, "fuzz.nrrd");
    if (layout.dataFile.empty())
      (void)farm::decodeNrrdData(layout, data + layout.dataOffset, size - layout.dataOffset, "fuzz.nrrd", "fuzz.nrrd");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
