// A buffer that grows and is never cleared, kept by a compositing thread from
// one frame to the next.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <memory>

#include "farm/core/huge_page_memory.h"

namespace worker {

// Memory that grows and is never cleared: compositing writes every byte before
// it reads it, and a frame-sized clear costs as much as the over itself.
// From 2 MiB up it asks for huge pages (transparent_hugepage=madvise): the
// shared-memory transport pins every page it copies (process_vm_readv); a
// 12 MB MPI ping-pong between 2 MiB pages takes 0.8 ms on the test VM, between
// 4 KiB pages 1.1-1.5 ms (best of 200).
class Scratch {
 public:
  template <class T>
  T* get(size_t count) {
    const size_t bytes = std::max<size_t>(count * sizeof(T), 1);
    if (bytes > capacity_) {
      data_.reset();
      capacity_ = 0;
      const farm::HugePageBlock b = farm::allocateHugePageMemory(bytes);
      data_.reset(static_cast<std::byte*>(b.data));
      capacity_ = b.bytes;
    }
    return reinterpret_cast<T*>(data_.get());
  }

 private:
  struct Free {
    void operator()(std::byte* p) const { std::free(p); }
  };
  std::unique_ptr<std::byte, Free> data_;
  size_t capacity_ = 0;
};


}  // namespace worker
