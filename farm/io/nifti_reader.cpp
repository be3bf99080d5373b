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

int16_t int16At(const std::vector<unsigned char>& b, size_t offset, Endian e) {
  float f;
  decodeSamples(&b[offset], 1, SampleType::Int16, e, &f);
  return int16_t(f);
}

float floatAt(const std::vector<unsigned char>& b, size_t offset, Endian e) {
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

DenseVolume readNifti(const std::string& path) {
  const std::vector<unsigned char> b = readMaybeGzipped(path);
  if (b.size() < kHeaderBytes)
    fail(path, "truncated NIfTI header: " + std::to_string(b.size()) + " of 348 bytes");

  // sizeof_hdr is 348 in the file's byte order: that is how the order is told.
  Endian e = Endian::Little;
  float hdrSize;
  decodeSamples(b.data(), 1, SampleType::Int32, Endian::Little, &hdrSize);
  if (hdrSize != 348.0f) {
    decodeSamples(b.data(), 1, SampleType::Int32, Endian::Big, &hdrSize);
    if (hdrSize != 348.0f) fail(path, "not a NIfTI-1 file (sizeof_hdr is not 348)");
    e = Endian::Big;
  }
  const char* magic = reinterpret_cast<const char*>(&b[kMagicOffset]);
  if (std::memcmp(magic, "ni1", 4) == 0)
    fail(path, "NIfTI header/image pairs (.hdr + .img, magic \"ni1\") are not supported; use a single .nii");
  if (std::memcmp(magic, "n+1", 4) != 0) fail(path, "not a NIfTI-1 single file (magic is not \"n+1\")");

  const int16_t rank = int16At(b, kDimOffset, e);
  if (rank < 3 || rank > 7) fail(path, "dim[0] = " + std::to_string(rank) + ", need a 3D volume");
  Vec3i dims;
  for (int i = 0; i < 3; ++i) dims[i] = int16At(b, kDimOffset + 2 * size_t(i + 1), e);
  for (int i = 4; i <= rank; ++i)
    if (int16At(b, kDimOffset + 2 * size_t(i), e) > 1)
      fail(path, "dim[" + std::to_string(i) + "] > 1: 4D NIfTI (several volumes) is not supported");

  const int16_t code = int16At(b, kDatatypeOffset, e);
  SampleType type;
  if (!niftiType(code, type)) fail(path, "unsupported NIfTI datatype " + std::to_string(code));

  Vec3f spacing;
  for (int i = 0; i < 3; ++i) {
    const float p = std::fabs(floatAt(b, kPixdimOffset + 4 * size_t(i + 1), e));
    spacing[i] = (std::isfinite(p) && p > 0) ? p : 1.0f;
  }
  const float voxOffset = floatAt(b, kVoxOffset, e);
  if (!std::isfinite(voxOffset) || voxOffset < float(kHeaderBytes) || voxOffset > float(b.size()))
    fail(path, "bad vox_offset " + std::to_string(voxOffset) + " (file has " + std::to_string(b.size()) +
                   " bytes)");
  const size_t offset = size_t(voxOffset);

  DenseVolume v = decodeDense(b.data() + offset, b.size() - offset, dims, type, e, path);
  v.spacing = spacing;
  const float slope = floatAt(b, kSlopeOffset, e), inter = floatAt(b, kInterOffset, e);
  if (slope != 0 && std::isfinite(slope) && std::isfinite(inter) && !(slope == 1 && inter == 0))
    for (float& x : v.values) x = x * slope + inter;
  return v;
}

}  // namespace farm
