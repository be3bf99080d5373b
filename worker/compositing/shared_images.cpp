#include "worker/compositing/shared_images.h"

#include <sys/statvfs.h>
#include <unistd.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include <spdlog/spdlog.h>

#include "worker/compositing/mpi_waiting.h"

namespace worker {

namespace {

constexpr size_t kHeaderBytes = 64;  // keeps the pixels 64-byte aligned

// Where Open MPI's shared windows keep their backing files (osc/sm).
std::string backingDirectory() {
  const char* dir = std::getenv("OMPI_MCA_osc_sm_backing_directory");
  return dir && *dir ? dir : "/dev/shm";
}

uint64_t freeBytes(const std::string& dir) {
  struct statvfs fs {};
  if (statvfs(dir.c_str(), &fs) != 0) return 0;
  return uint64_t(fs.f_bavail) * uint64_t(fs.f_frsize);
}

}  // namespace

SharedImages::SharedImages(MPI_Comm comm) {
  checkMpi(MPI_Comm_dup(comm, &comm_), "MPI_Comm_dup");
  MPI_Comm_size(comm_, &ranks_);
  MPI_Comm_rank(comm_, &rank_);
  usable_ = ranksOnThisNode(comm_) == ranks_;
}

SharedImages::~SharedImages() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (finalized) return;
  release();
  MPI_Comm_free(&comm_);
}

void SharedImages::release() {
  if (window_ == MPI_WIN_NULL) return;
  MPI_Win_unlock_all(window_);
  MPI_Win_free(&window_);
  parts_.clear();
  pixels_ = 0;
}

bool SharedImages::reserve(int width, int height) {
  if (!usable_) return false;
  const size_t pixels = size_t(width) * size_t(height);
  if (window_ != MPI_WIN_NULL && pixels <= pixels_) return true;
  release();
  // Pages of a shared window are only claimed when first written: a tmpfs
  // without room for them kills the process then (SIGBUS), so look first.
  const uint64_t needed = uint64_t(ranks_ + 1) * (kHeaderBytes + pixels * sizeof(farm::RGBA));
  const uint64_t free = freeBytes(backingDirectory());
  int fits = free >= needed + needed / 8 ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &fits, 1, MPI_INT, MPI_MIN, comm_);
  if (!fits) {
    usable_ = false;
    if (rank_ == 0) {
      char host[256] = "?";
      gethostname(host, sizeof host - 1);
      spdlog::warn("compositing: {} on {} has {:.1f} MB free, shared images of {}x{} frames for its {} ranks need "
                   "{:.1f} MB: sending messages there instead (mpirun --mca osc_sm_backing_directory DIR picks "
                   "another place)",
                   backingDirectory(), host, free / 1e6, width, height, ranks_, needed / 1e6);
    }
    return false;
  }
  MPI_Info info;
  MPI_Info_create(&info);
  MPI_Info_set(info, "alloc_shared_noncontig", "true");
  const MPI_Aint bytes = MPI_Aint(kHeaderBytes + (rank_ == 0 ? 2 : 1) * pixels * sizeof(farm::RGBA));
  void* base = nullptr;
  const int rc = MPI_Win_allocate_shared(bytes, 1, info, comm_, &base, &window_);
  MPI_Info_free(&info);
  checkMpi(rc, "MPI_Win_allocate_shared");
  checkMpi(MPI_Win_lock_all(MPI_MODE_NOCHECK, window_), "MPI_Win_lock_all");
  parts_.assign(size_t(ranks_), Part{});
  for (int r = 0; r < ranks_; ++r) {
    MPI_Aint size = 0;
    int unit = 0;
    void* p = nullptr;
    checkMpi(MPI_Win_shared_query(window_, r, &size, &unit, &p), "MPI_Win_shared_query");
    auto* bytesOf = static_cast<unsigned char*>(p);
    Part& part = parts_[size_t(r)];
    part.header = reinterpret_cast<int32_t*>(bytesOf);
    part.partial = reinterpret_cast<farm::RGBA*>(bytesOf + kHeaderBytes);
    if (r == 0) part.frame = part.partial + pixels;
  }
  pixels_ = pixels;
  return true;
}

farm::PixelMemory SharedImages::partialMemory(int width, int height) {
  if (!reserve(width, height)) return {};
  return {parts_[size_t(rank_)].partial, pixels_};
}

farm::PixelMemory SharedImages::frameMemory(int width, int height) const {
  if (rank_ != 0 || window_ == MPI_WIN_NULL || size_t(width) * size_t(height) > pixels_)
    throw std::logic_error("SharedImages::frameMemory: on rank 0, after reserve for the frame's size");
  return {parts_[0].frame, pixels_};
}

farm::Rect2i SharedImages::tileOf(int rank, int width, int height) const {
  const auto row = [&](int r) { return int(int64_t(height) * r / ranks_); };
  return {0, row(rank), width, row(rank + 1)};
}

void SharedImages::synchronize(bool sleepy) {
  MPI_Win_sync(window_);
  barrier(sleepy, comm_);
  MPI_Win_sync(window_);
}

}  // namespace worker
