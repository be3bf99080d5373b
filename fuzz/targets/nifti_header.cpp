// The NIfTI-1 reader (farm/io/nifti_reader.cpp) on arbitrary bytes as a .nii
// file (inflated first when they start with the gzip magic, as readNifti
// does): the header parse, then the voxels. Bad input may be refused with a
// std::runtime_error naming the file, never crash.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "farm/io/file_bytes.h"
#include "farm/io/nifti_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    std::vector<unsigned char> bytes(data, data + size);
    if (farm::looksGzipped(bytes)) bytes = farm::gunzip(bytes.data(), bytes.size(), "fuzz.nii.gz");
    const farm::NiftiLayout layout = farm::parseNiftiHeader(bytes.data(), bytes.size(), "fuzz.nii");
    (void)farm::decodeNifti(layout, bytes.data(), bytes.size(), "fuzz.nii");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
