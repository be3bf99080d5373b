#include "farm/io/file_bytes.h"

#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace farm {

std::vector<unsigned char> readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error(path + ": cannot open (" + std::strerror(errno) + ")");
  const std::streamoff size = in.tellg();
  std::vector<unsigned char> bytes(size_t(size > 0 ? size : 0));
  in.seekg(0);
  if (!bytes.empty() && !in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size())))
    throw std::runtime_error(path + ": read error");
  return bytes;
}

bool looksGzipped(const std::vector<unsigned char>& bytes) {
  return bytes.size() >= 2 && bytes[0] == 0x1f && bytes[1] == 0x8b;
}

std::vector<unsigned char> gunzip(const unsigned char* data, size_t size, const std::string& path,
                                  size_t expectedBytes) {
  // Deflate expands at most 1032 times (zlib's FAQ): a header's promise of
  // more is not believed before the data deliver it.
  const size_t mostPossible = size > (SIZE_MAX - 1024) / 1032 ? SIZE_MAX : size * 1032 + 1024;
  std::vector<unsigned char> out(expectedBytes > 0 ? std::min(expectedBytes, mostPossible) : size * 4 + 1024);
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK)  // +32: accept gzip and zlib headers
    throw std::runtime_error(path + ": zlib init failed");
  zs.next_in = const_cast<unsigned char*>(data);
  size_t produced = 0, consumed = 0;
  for (;;) {
    if (produced == out.size()) out.resize(out.size() * 2);
    // zlib counts in uInt: feed and drain in pieces of at most 1 GiB.
    const size_t inChunk = std::min<size_t>(size - consumed, size_t(1) << 30);
    const size_t outChunk = std::min<size_t>(out.size() - produced, size_t(1) << 30);
    zs.next_in = const_cast<unsigned char*>(data + consumed);
    zs.avail_in = uInt(inChunk);
    zs.next_out = out.data() + produced;
    zs.avail_out = uInt(outChunk);
    const int rc = inflate(&zs, Z_NO_FLUSH);
    consumed += inChunk - zs.avail_in;
    produced += outChunk - zs.avail_out;
    if (rc == Z_STREAM_END) {
      // A .gz file may hold several members one after another.
      if (consumed < size && data[consumed] == 0x1f) {
        inflateReset(&zs);
        continue;
      }
      break;
    }
    if (rc == Z_OK) continue;
    if (rc == Z_BUF_ERROR && zs.avail_out == 0) continue;  // out of room: grow and go on
    inflateEnd(&zs);
    if (rc == Z_BUF_ERROR || consumed >= size)
      throw std::runtime_error(path + ": gzip stream is truncated (ends after " + std::to_string(produced) +
                               " decompressed bytes)");
    throw std::runtime_error(path + ": gzip stream is corrupt (" + (zs.msg ? zs.msg : "inflate error") + ")");
  }
  inflateEnd(&zs);
  out.resize(produced);
  return out;
}

std::vector<unsigned char> readMaybeGzipped(const std::string& path) {
  std::vector<unsigned char> bytes = readFileBytes(path);
  if (!looksGzipped(bytes)) return bytes;
  return gunzip(bytes.data(), bytes.size(), path);
}

}  // namespace farm
