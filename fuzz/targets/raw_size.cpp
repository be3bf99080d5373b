// The raw importer's size arithmetic (farm/io/raw_reader.cpp): the layout a
// user gives on farm-convert's command line (dims, sample type, header bytes)
// against the size of the file. The input is
//   bytes 0-11   dims x, y, z (int32, little endian)
//   byte  12     sample type (mod 8)
//   byte  13     endian (bit 0)
//   bytes 14-21  header bytes (uint64, little endian)
//   bytes 22-29  the file size to check against (uint64, little endian)
//   bytes 30-    the file itself
// The size check must refuse every mismatch with a std::runtime_error and
// never overflow; when it accepts the layout for the bytes at hand, decoding
// them must stay inside them.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "farm/io/raw_reader.h"

namespace {

template <typename T>
T take(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  constexpr size_t kFixed = 30;
  if (size < kFixed) return 0;
  farm::RawLayout layout;
  layout.dims = {take<int32_t>(data), take<int32_t>(data + 4), take<int32_t>(data + 8)};
  layout.type = farm::SampleType(data[12] % 8);
  layout.endian = data[13] & 1 ? farm::Endian::Big : farm::Endian::Little;
  layout.headerBytes = take<uint64_t>(data + 14);
  const uint64_t claimedSize = take<uint64_t>(data + 22);
  const uint8_t* file = data + kFixed;
  const size_t fileSize = size - kFixed;
  try {
    farm::checkRawFileSize(layout, claimedSize, "fuzz.raw");
  } catch (const std::runtime_error&) {
  }
  try {
    farm::checkRawFileSize(layout, fileSize, "fuzz.raw");
    // Accepted: the voxels are exactly the bytes after the header.
    (void)farm::decodeDense(file + layout.headerBytes, fileSize - size_t(layout.headerBytes), layout.dims, layout.type,
                            layout.endian, "fuzz.raw");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
