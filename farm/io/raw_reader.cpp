#include "farm/io/raw_reader.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace farm {

uint64_t denseBytes(Vec3i dims, SampleType type, const std::string& what) {
  if (dims.x <= 0 || dims.y <= 0 || dims.z <= 0)
    throw std::runtime_error(what + ": dimensions must be positive, got " + dims.toString());
  return uint64_t(dims.volume()) * sampleBytes(type);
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

DenseVolume readRaw(const std::string& path, const RawLayout& layout) {
  std::error_code ec;
  const uint64_t actual = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error(path + ": cannot read (" + ec.message() + ")");
  const uint64_t expected = layout.headerBytes + denseBytes(layout.dims, layout.type, path);
  if (actual != expected)
    throw std::runtime_error(path + ": file size does not match the raw layout: expected " +
                             std::to_string(expected) + " bytes (" + std::to_string(layout.headerBytes) +
                             " header + " + layout.dims.toString() + " x " + sampleTypeName(layout.type) +
                             "), actual " + std::to_string(actual) + " bytes");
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
