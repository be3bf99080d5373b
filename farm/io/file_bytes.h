// Whole-file reads and gzip inflation for the importers. Errors are
// std::runtime_error messages that start with the file name.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace farm {

std::vector<unsigned char> readFileBytes(const std::string& path);

bool looksGzipped(const std::vector<unsigned char>& bytes);

// Inflates a gzip (or zlib) stream, concatenated gzip members included.
// `path` only names the file in errors (corrupt or truncated stream).
// `expectedBytes` sizes the first allocation, at most what `size` bytes of
// deflate data can hold (1032 times), so a header cannot make it allocate
// more than its data could fill.
std::vector<unsigned char> gunzip(const unsigned char* data, size_t size, const std::string& path,
                                  size_t expectedBytes = 0);

// Reads a file and inflates it when it starts with the gzip magic.
std::vector<unsigned char> readMaybeGzipped(const std::string& path);

}  // namespace farm
