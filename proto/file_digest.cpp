#include "proto/file_digest.h"

#include <sodium.h>

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

namespace wire {

namespace {

std::string hex(const unsigned char* digest) {
  static const char* const digits = "0123456789abcdef";
  std::string s;
  for (size_t i = 0; i < crypto_hash_sha256_BYTES; ++i) {
    s += digits[digest[i] >> 4];
    s += digits[digest[i] & 15];
  }
  return s;
}

}  // namespace

std::string sha256Hex(const void* data, size_t size) {
  unsigned char digest[crypto_hash_sha256_BYTES];
  crypto_hash_sha256(digest, static_cast<const unsigned char*>(data), size);
  return hex(digest);
}

std::string sha256File(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw std::runtime_error(path + ": cannot read");
  crypto_hash_sha256_state state;
  crypto_hash_sha256_init(&state);
  std::vector<unsigned char> buf(1 << 20);
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), f.get())) > 0) crypto_hash_sha256_update(&state, buf.data(), n);
  if (std::ferror(f.get())) throw std::runtime_error(path + ": read error");
  unsigned char digest[crypto_hash_sha256_BYTES];
  crypto_hash_sha256_final(&state, digest);
  return hex(digest);
}

}  // namespace wire
