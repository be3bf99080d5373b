// SHA-256 of files and bytes (libsodium), as lower-case hex: the checksum that
// fetch carries for every result file. Also random hex strings from the same
// library: client request ids, task tokens.
#pragma once

#include <cstddef>
#include <string>

namespace wire {

std::string sha256Hex(const void* data, size_t size);
// Throws std::runtime_error when the file cannot be read.
std::string sha256File(const std::string& path);

std::string toHex(const unsigned char* bytes, size_t size);
// `bytes` random bytes (libsodium's generator) as hex.
std::string randomHex(size_t bytes = 16);

}  // namespace wire
