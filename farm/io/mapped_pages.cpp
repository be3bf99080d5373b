#include "farm/io/mapped_pages.h"

#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace farm {

uint64_t dropMappedPages(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return 0;
  std::ifstream maps("/proc/self/maps");
  std::string line;
  uint64_t bytes = 0;
  // "start-end perms offset major:minor inode path"
  while (std::getline(maps, line)) {
    unsigned long long start = 0, end = 0, offset = 0, inode = 0;
    unsigned major = 0, minor = 0;
    char perms[8] = {};
    if (std::sscanf(line.c_str(), "%llx-%llx %7s %llx %x:%x %llu", &start, &end, perms, &offset, &major, &minor,
                    &inode) != 7)
      continue;
    if (inode != st.st_ino || major != ::major(st.st_dev) || minor != ::minor(st.st_dev)) continue;
    if (perms[1] == 'w') continue;  // only read-only mappings: nothing there can be lost
    if (::madvise(reinterpret_cast<void*>(start), size_t(end - start), MADV_DONTNEED) == 0) bytes += end - start;
  }
  return bytes;
}

}  // namespace farm
