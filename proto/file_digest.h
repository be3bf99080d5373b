// SHA-256 of files and bytes (libsodium), as lower-case hex: the checksum that
// fetch carries for every result file.
#pragma once

#include <cstddef>
#include <string>

namespace wire {

std::string sha256Hex(const void* data, size_t size);
// Throws std::runtime_error when the file cannot be read.
std::string sha256File(const std::string& path);

}  // namespace wire
