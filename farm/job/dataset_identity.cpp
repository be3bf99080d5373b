#include "farm/job/dataset_identity.h"

#include <sys/stat.h>

#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "farm/core/fnv1a.h"

namespace farm {

namespace {

constexpr off_t kHashedFileBytes = 1 << 20;

uint64_t contentHash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot be read any more");
  Fnv1a64 h;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    h.add(buf, std::size_t(in.gcount()));
    if (!in) break;
  }
  return h.value();
}

}  // namespace

std::string datasetKey(const DatasetSpec& d) {
  std::ostringstream os;
  os << int(d.source) << '|' << d.grid << '|' << d.resolution << '|' << d.timesteps << '|' << d.path;
  for (const std::string& f : d.files) os << '|' << f;
  return os.str();
}

std::string datasetStamp(const DatasetSpec& d) {
  std::ostringstream os;
  for (const std::string& f : d.files) {
    struct stat st {};
    if (::stat(f.c_str(), &st) != 0) throw std::runtime_error(f + ": cannot be read any more");
    os << st.st_size << ':' << st.st_ino << ':' << st.st_mtim.tv_sec << '.' << st.st_mtim.tv_nsec;
    if (st.st_size <= kHashedFileBytes) os << ':' << std::hex << contentHash(f) << std::dec;
    os << ';';
  }
  return os.str();
}

}  // namespace farm
