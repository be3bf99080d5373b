#pragma once
// FNV-1a (Fowler, Noll, Vo): a fast hash that is the same in every run and
// build. For change detection and stable names, not against tampering.
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace farm {

// The 64-bit hash, fed piece by piece.
class Fnv1a64 {
 public:
  void add(const void* bytes, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(bytes);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ p[i]) * 1099511628211ull;
  }
  void add(std::string_view text) { add(text.data(), text.size()); }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 14695981039346656037ull;
};

// The 32-bit hash of a text (short names, port choices).
inline uint32_t fnv1a32(std::string_view text) {
  uint32_t h = 2166136261u;
  for (const unsigned char c : text) h = (h ^ c) * 16777619u;
  return h;
}

}  // namespace farm
