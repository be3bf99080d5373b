#include "farm/core/huge_page_memory.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <new>

namespace farm {

HugePageBlock allocateHugePageMemory(size_t bytes) {
  bytes = std::max<size_t>(bytes, 1);
  const size_t align = bytes >= kHugePageBytes ? kHugePageBytes : 64;
  HugePageBlock b;
  b.bytes = (bytes + align - 1) / align * align;
  b.data = std::aligned_alloc(align, b.bytes);
  if (!b.data) throw std::bad_alloc();
  if (align == kHugePageBytes) ::madvise(b.data, b.bytes, MADV_HUGEPAGE);
  return b;
}

}  // namespace farm
