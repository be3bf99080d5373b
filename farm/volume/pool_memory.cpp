#include "farm/volume/pool_memory.h"

#include <sys/mman.h>

#include <cstdlib>
#include <deque>
#include <mutex>
#include <new>

namespace farm {

namespace {

constexpr size_t kHugePage = size_t(2) << 20;
constexpr size_t kKeptBlocks = 2;

std::mutex& keptMutex() {
  static std::mutex m;
  return m;
}
std::deque<PoolBlock>& kept() {  // oldest first
  static std::deque<PoolBlock> k;
  return k;
}

}  // namespace

PoolBlock acquirePoolMemory(size_t bytes) {
  if (bytes == 0) return {};
  {
    std::lock_guard<std::mutex> lock(keptMutex());
    auto& k = kept();
    auto best = k.end();
    for (auto it = k.begin(); it != k.end(); ++it)
      if (it->bytes >= bytes && it->bytes / 2 <= bytes && (best == k.end() || it->bytes < best->bytes)) best = it;
    if (best != k.end()) {
      const PoolBlock b = *best;
      k.erase(best);
      return b;
    }
  }
  PoolBlock b;
  if (bytes >= kHugePage) {
    // Huge pages where the kernel offers them (transparent_hugepage=madvise):
    // one fault per 2 MiB instead of 512.
    b.bytes = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    b.data = std::aligned_alloc(kHugePage, b.bytes);
    if (b.data) ::madvise(b.data, b.bytes, MADV_HUGEPAGE);
  } else {
    b.bytes = bytes;
    b.data = std::malloc(bytes);
  }
  if (!b.data) throw std::bad_alloc();
  return b;
}

void releasePoolMemory(PoolBlock block) {
  if (!block.data) return;
  PoolBlock drop;
  {
    std::lock_guard<std::mutex> lock(keptMutex());
    auto& k = kept();
    k.push_back(block);
    if (k.size() > kKeptBlocks) {
      drop = k.front();
      k.pop_front();
    }
  }
  std::free(drop.data);
}

size_t trimPoolMemory() {
  std::deque<PoolBlock> all;
  {
    std::lock_guard<std::mutex> lock(keptMutex());
    all.swap(kept());
  }
  size_t bytes = 0;
  for (const PoolBlock& b : all) {
    bytes += b.bytes;
    std::free(b.data);
  }
  return bytes;
}

size_t keptPoolMemory() {
  std::lock_guard<std::mutex> lock(keptMutex());
  size_t bytes = 0;
  for (const PoolBlock& b : kept()) bytes += b.bytes;
  return bytes;
}

}  // namespace farm
