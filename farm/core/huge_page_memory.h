// Large buffers in huge pages where the kernel offers them
// (transparent_hugepage=madvise): one page fault per 2 MiB instead of 512,
// and a shared-memory MPI transport pins one page per 2 MiB it copies. Used
// by the brick pool, the compositing workspace and bench_compositing.
#pragma once

#include <cstddef>

namespace farm {

inline constexpr size_t kHugePageBytes = size_t(2) << 20;

struct HugePageBlock {
  void* data = nullptr;
  size_t bytes = 0;  // usable bytes (>= the request)
};

// At least `bytes` (1 for 0): from 2 MiB up rounded to whole huge pages,
// aligned to them and advised MADV_HUGEPAGE; below, 64-byte aligned. Not
// cleared. Free with std::free. Throws std::bad_alloc.
HugePageBlock allocateHugePageMemory(size_t bytes);

}  // namespace farm
