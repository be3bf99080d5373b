#include "farm/volume/pool_memory.h"

#include <cstdlib>
#include <deque>
#include <mutex>

namespace farm {

namespace {

constexpr size_t kKeptBlocks = 2;

std::mutex& keptMutex() {
  static std::mutex m;
  return m;
}
// Oldest first; freed when the process ends (else a leak checker sees them
// unreachable once the deque itself is destroyed).
struct KeptBlocks : std::deque<PoolBlock> {
  ~KeptBlocks() {
    for (const PoolBlock& b : *this) std::free(b.data);
  }
};
std::deque<PoolBlock>& kept() {
  static KeptBlocks k;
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
  return allocateHugePageMemory(bytes);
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
