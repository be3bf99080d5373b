#include "farm/core/atomic_file.h"

#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace farm {

AtomicFile::AtomicFile(std::string finalPath) : final_(std::move(finalPath)) {
  const std::filesystem::path p(final_);
  // Keep the extension last: some writers pick the format from it.
  temp_ = (p.parent_path() / ("." + p.stem().string() + ".partial-" + std::to_string(::getpid()) +
                              p.extension().string()))
              .string();
}

AtomicFile::~AtomicFile() {
  if (!committed_) std::remove(temp_.c_str());
}

void AtomicFile::commit() {
  if (std::rename(temp_.c_str(), final_.c_str()) != 0)
    throw std::runtime_error("cannot move " + temp_ + " to " + final_ + ": " + std::strerror(errno));
  committed_ = true;
}

}  // namespace farm
