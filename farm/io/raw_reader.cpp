#include "farm/io/raw_reader.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace farm {

namespace {

// Sizes stay below 2^62 bytes: products of them never overflow 64 bits, and
// every voxel count fits Vec3i::volume() (int64) and size_t.
constexpr uint64_t kMaxBytes = uint64_t(1) << 62;

}  // namespace

uint64_t denseBytes(Vec3i dims, SampleType type, const std::string& what) {
  if (dims.x <= 0 || dims.y <= 0 || dims.z <= 0)
    throw std::runtime_error(what + ": dimensions must be positive, got " + dims.toString());
  // x * y < 2^62 for int dims; only the last two products can overflow. The
  // decoded volume holds 4-byte floats, so that size must fit too.
  uint64_t voxels = uint64_t(dims.x) * uint64_t(dims.y), bytes = 0;
  const uint64_t widest = std::max<uint64_t>(sampleBytes(type), sizeof(float));
  if (__builtin_mul_overflow(voxels, uint64_t(dims.z), &voxels) || __builtin_mul_overflow(voxels, widest, &bytes) ||
      bytes >= kMaxBytes)
    throw std::runtime_error(what + ": dimensions " + dims.toString() +
                             " are too large: their voxels do not fit in 2^62 bytes");
  return voxels * sampleBytes(type);
}

DenseVolume decodeDense(const unsigned char* bytes, size_t available, Vec3i dims, SampleType type,
                        Endian endian, const std::string& what) {
  const uint64_t need = denseBytes(dims, type, what);
  if (available < need)
    throw std::runtime_error(what + ": truncated voxel data: expected " + std::to_string(need) + " bytes (" +
                             dims.toString() + " x " + sampleTypeName(type) + "), got " +
                             std::to_string(available));
  DenseVolume v;
  v.dims = dims;
  v.values.resize(size_t(dims.volume()));
  decodeSamples(bytes, v.values.size(), type, endian, v.values.data());
  return v;
}

uint64_t rawFileBytes(const RawLayout& layout, const std::string& what) {
  const uint64_t voxels = denseBytes(layout.dims, layout.type, what);
  if (layout.headerBytes >= kMaxBytes)
    throw std::runtime_error(what + ": a header of " + std::to_string(layout.headerBytes) + " bytes is too large");
  return layout.headerBytes + voxels;  // both below 2^62: no overflow
}

void checkRawFileSize(const RawLayout& layout, uint64_t actual, const std::string& what) {
  const uint64_t expected = rawFileBytes(layout, what);
  if (actual != expected)
    throw std::runtime_error(what + ": file size does not match the raw layout: expected " +
                             std::to_string(expected) + " bytes (" + std::to_string(layout.headerBytes) +
                             " header + " + layout.dims.toString() + " x " + sampleTypeName(layout.type) +
                             "), actual " + std::to_string(actual) + " bytes");
}

DenseVolume readRaw(const std::string& path, const RawLayout& layout) {
  std::error_code ec;
  const uint64_t actual = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error(path + ": cannot read (" + ec.message() + ")");
  checkRawFileSize(layout, actual, path);
  const uint64_t expected = actual;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open (" + std::strerror(errno) + ")");
  std::vector<unsigned char> data(size_t(expected - layout.headerBytes));
  in.seekg(std::streamoff(layout.headerBytes));
  if (!in.read(reinterpret_cast<char*>(data.data()), std::streamsize(data.size())))
    throw std::runtime_error(path + ": read error");
  DenseVolume v = decodeDense(data.data(), data.size(), layout.dims, layout.type, layout.endian, path);
  v.spacing = layout.spacing;
  return v;
}

}  // namespace farm
