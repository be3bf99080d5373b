// Memory for brick pools, kept for the next pool when one is freed.
//
// Fresh memory costs a page fault and the zeroing of every page when it is
// first written: measured on the 2-core test VM, 1.1 s (huge pages) to 3.4 s
// (4 KiB pages) of kernel time for the 768 MiB pool of a 512^3 volume, as
// much as all the rest of its load. A time series frees one step's pool
// about when it loads the next, so a freed pool's memory (pages already
// mapped) is kept and handed to the next pool that fits. At most two blocks
// are kept: a step and a blend partner; a third frees the oldest.
#pragma once

#include <cstddef>

#include "farm/core/huge_page_memory.h"

namespace farm {

using PoolBlock = HugePageBlock;  // usable bytes >= the request

// A block of at least `bytes`: a kept one that fits (the smallest of at most
// twice the request), else a new one (huge pages advised from 2 MiB up).
// Throws std::bad_alloc.
PoolBlock acquirePoolMemory(size_t bytes);
// Keeps the block for a later acquirePoolMemory (or frees it, see above).
void releasePoolMemory(PoolBlock block);
// Frees every kept block; returns their bytes.
size_t trimPoolMemory();

}  // namespace farm
