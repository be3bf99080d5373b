// Headerless (or fixed-header) raw volumes: the layout comes from the user.
#pragma once

#include <cstdint>
#include <string>

#include "farm/io/dense_volume.h"
#include "farm/io/sample_type.h"

namespace farm {

struct RawLayout {
  Vec3i dims;
  SampleType type = SampleType::UInt8;
  Endian endian = Endian::Little;
  uint64_t headerBytes = 0;  // skipped before the first sample
  Vec3f spacing{1, 1, 1};
};

// The file must hold exactly headerBytes + dims.volume() * sampleBytes(type)
// bytes; anything else is an error that gives expected and actual sizes.
DenseVolume readRaw(const std::string& path, const RawLayout& layout);

// headerBytes + dims.volume() * sampleBytes(type): the size a raw file must
// have; the same errors as denseBytes, and one for a header of 2^62 bytes or more.
uint64_t rawFileBytes(const RawLayout& layout, const std::string& what);
// The error readRaw gives when a file of `actualBytes` does not fit `layout`.
void checkRawFileSize(const RawLayout& layout, uint64_t actualBytes, const std::string& what);

// Decodes dims.volume() samples from `bytes`, of which `available` exist
// (shared by the NRRD and NIfTI readers). `what` names the source in errors.
DenseVolume decodeDense(const unsigned char* bytes, size_t available, Vec3i dims, SampleType type,
                        Endian endian, const std::string& what);

// dims.volume() * bytes per sample, with a clear error for non-positive dims
// and for dims whose voxels (as 4-byte floats) would need 2^62 bytes or more.
uint64_t denseBytes(Vec3i dims, SampleType type, const std::string& what);

}  // namespace farm
