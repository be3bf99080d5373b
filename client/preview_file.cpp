#include "client/preview_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "farm/core/atomic_file.h"

namespace client {

void PreviewFile::offer(const volfarm::wire::JobStatus& job) {
  if (job.has_preview()) held_ = job.preview();
  if (!held_) return;
  if (written_ > 0 && std::chrono::steady_clock::now() - lastWrite_ < minGap_) return;
  write(*held_);
  held_.reset();
}

void PreviewFile::flush() {
  if (held_) write(*held_);
  held_.reset();
}

void PreviewFile::write(const volfarm::wire::FramePreview& p) {
  farm::AtomicFile out(path_);
  {
    std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(out.tempPath().c_str(), "wb"), &std::fclose);
    if (!f) throw std::runtime_error("--preview " + path_ + ": cannot write: " + std::strerror(errno));
    if (std::fwrite(p.png().data(), 1, p.png().size(), f.get()) != p.png().size() || std::fflush(f.get()) != 0)
      throw std::runtime_error("--preview " + path_ + ": cannot write: " + std::strerror(errno));
  }
  out.commit();
  last_ = p;
  last_.clear_png();
  lastWrite_ = std::chrono::steady_clock::now();
  ++written_;
}

}  // namespace client
