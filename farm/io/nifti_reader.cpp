#include "farm/io/nifti_reader.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "farm/io/file_bytes.h"
#include "farm/io/raw_reader.h"

namespace farm {
namespace {

constexpr size_t kHeaderBytes = 348;

// Field offsets of the NIfTI-1 header (nifti1.h).
constexpr size_t kDimOffset = 40, kDatatypeOffset = 70, kPixdimOffset = 76, kVoxOffset = 108,
                 kSlopeOffset = 112, kInterOffset = 116, kMagicOffset = 344;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

int16_t int16At(const unsigned char* b, size_t offset, Endian e) {
  float f;
  decodeSamples(&b[offset], 1, SampleType::Int16, e, &f);
  return int16_t(f);
}

float floatAt(const unsigned char* b, size_t offset, Endian e) {
  float f;
  decodeSamples(&b[offset], 1, SampleType::Float32, e, &f);
  return f;
}

bool niftiType(int16_t code, SampleType& out) {
  switch (code) {
    case 2: out = SampleType::UInt8; return true;
    case 4: out = SampleType::Int16; return true;
    case 8: out = SampleType::Int32; return true;
    case 16: out = SampleType::Float32; return true;
    case 64: out = SampleType::Float64; return true;
    case 256: out = SampleType::Int8; return true;
    case 512: out = SampleType::UInt16; return true;
    case 768: out = SampleType::UInt32; return true;
    default: return false;
  }
}

}  // namespace

NiftiLayout parseNiftiHeader(const unsigned char* b, size_t size, const std::string& path) {
  if (size < kHeaderBytes) fail(path, "truncated NIfTI header: " + std::to_string(size) + " of 348 bytes");
  NiftiLayout l;
  // sizeof_hdr is 348 in the file's byte order: that is how the order is told.
  Endian& e = l.endian;
  float hdrSize;
  decodeSamples(b, 1, SampleType::Int32, Endian::Little, &hdrSize);
  if (hdrSize != 348.0f) {
    decodeSamples(b, 1, SampleType::Int32, Endian::Big, &hdrSize);
    if (hdrSize != 348.0f) fail(path, "not a NIfTI-1 file (sizeof_hdr is not 348)");
    e = Endian::Big;
  }
  const char* magic = reinterpret_cast<const char*>(&b[kMagicOffset]);
  if (std::memcmp(magic, "ni1", 4) == 0)
    fail(path, "NIfTI header/image pairs (.hdr + .img, magic \"ni1\") are not supported; use a single .nii");
  if (std::memcmp(magic, "n+1", 4) != 0) fail(path, "not a NIfTI-1 single file (magic is not \"n+1\")");

  const int16_t rank = int16At(b, kDimOffset, e);
  if (rank < 3 || rank > 7) fail(path, "dim[0] = " + std::to_string(rank) + ", need a 3D volume");
  for (int i = 0; i < 3; ++i) l.dims[i] = int16At(b, kDimOffset + 2 * size_t(i + 1), e);
  for (int i = 4; i <= rank; ++i)
    if (int16At(b, kDimOffset + 2 * size_t(i), e) > 1)
      fail(path, "dim[" + std::to_string(i) + "] > 1: 4D NIfTI (several volumes) is not supported");

  const int16_t code = int16At(b, kDatatypeOffset, e);
  if (!niftiType(code, l.type)) fail(path, "unsupported NIfTI datatype " + std::to_string(code));

  for (int i = 0; i < 3; ++i) {
    const float p = std::fabs(floatAt(b, kPixdimOffset + 4 * size_t(i + 1), e));
    l.spacing[i] = (std::isfinite(p) && p > 0) ? p : 1.0f;
  }
  const float voxOffset = floatAt(b, kVoxOffset, e);
  // float(size) rounds for files over 16 MiB: compare whole bytes too.
  if (!std::isfinite(voxOffset) || voxOffset < float(kHeaderBytes) || voxOffset > float(size) ||
      size_t(voxOffset) > size)
    fail(path, "bad vox_offset " + std::to_string(voxOffset) + " (file has " + std::to_string(size) + " bytes)");
  l.voxOffset = size_t(voxOffset);
  l.slope = floatAt(b, kSlopeOffset, e);
  l.inter = floatAt(b, kInterOffset, e);
  return l;
}

DenseVolume decodeNifti(const NiftiLayout& l, const unsigned char* b, size_t size, const std::string& path) {
  DenseVolume v = decodeDense(b + l.voxOffset, size - l.voxOffset, l.dims, l.type, l.endian, path);
  v.spacing = l.spacing;
  if (l.slope != 0 && std::isfinite(l.slope) && std::isfinite(l.inter) && !(l.slope == 1 && l.inter == 0))
    for (float& x : v.values) x = x * l.slope + l.inter;
  return v;
}

DenseVolume readNifti(const std::string& path) {
  const std::vector<unsigned char> b = readMaybeGzipped(path);
  return decodeNifti(parseNiftiHeader(b.data(), b.size(), path), b.data(), b.size(), path);
}

}  // namespace farm
