#include "proto/file_digest.h"

#include <sodium.h>

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

namespace wire {

std::string toHex(const unsigned char* bytes, size_t size) {
  static const char* const digits = "0123456789abcdef";
  std::string s;
  for (size_t i = 0; i < size; ++i) s += {digits[bytes[i] >> 4], digits[bytes[i] & 15]};
  return s;
}

std::string randomHex(size_t bytes) {
  if (sodium_init() < 0) throw std::runtime_error("libsodium does not start");
  std::vector<unsigned char> b(bytes);
  randombytes_buf(b.data(), b.size());
  return toHex(b.data(), b.size());
}

std::string sha256Hex(const void* data, size_t size) {
  unsigned char digest[crypto_hash_sha256_BYTES];
  crypto_hash_sha256(digest, static_cast<const unsigned char*>(data), size);
  return toHex(digest, sizeof digest);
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
  return toHex(digest, sizeof digest);
}

}  // namespace wire
