// NRRD volumes (teem's format): attached (.nrrd) and detached (.nhdr + data
// file) headers, 3 dimensions, encodings raw, gzip and ascii, spacing from
// "spacings" or the lengths of "space directions".
#pragma once

#include <cstddef>
#include <string>

#include "farm/io/dense_volume.h"
#include "farm/io/sample_type.h"

namespace farm {

// What a NRRD header says about the voxels: how many, of what type, where and
// how they are stored.
struct NrrdLayout {
  Vec3i dims;
  SampleType type = SampleType::UInt8;
  Endian endian = Endian::Little;
  std::string encoding;      // "raw", "gzip" or "ascii" (aliases gz, text, txt mapped)
  Vec3f spacing{1, 1, 1};
  std::string dataFile;      // detached data as written in the header; "" when attached
  int lineSkip = 0;          // lines to skip in the data before byteSkip
  long long byteSkip = 0;    // bytes to skip; -1 (raw only): the data are the last bytes
  size_t dataOffset = 0;     // attached data: the first byte after the header
};

// Parses the header at the start of `bytes` (the whole file for attached
// data). `path` names the file in errors ("path:line: what").
NrrdLayout parseNrrdHeader(const unsigned char* bytes, size_t size, const std::string& path);

// Decodes the voxels from `data`: the attached bytes after dataOffset, or the
// detached file's bytes. `path` names the header, `dataName` the data in errors.
DenseVolume decodeNrrdData(const NrrdLayout& layout, const unsigned char* data, size_t size, const std::string& path,
                           const std::string& dataName);

// Both of the above on a file, reading a detached data file relative to it.
DenseVolume readNrrd(const std::string& path);

}  // namespace farm
