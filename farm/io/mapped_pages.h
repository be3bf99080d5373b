// The resident pages of a file that this process has mapped read-only.
//
// OpenVDB reads a file through one memory mapping of all of it (delayed
// loading): every leaf's bytes, once read, stay mapped and count in the
// process's resident memory (VmRSS, Slurm's MaxRSS) until the file is closed,
// a second copy of the volume beside its bricks. Dropping them from the
// mapping keeps them in the page cache (a later read maps them again without
// disk I/O); only this process's accounting of them goes.
#pragma once

#include <cstdint>
#include <string>

namespace farm {

// Drops this process's resident pages of every read-only mapping of `path`
// (matched by device and inode). Returns the bytes of the mappings (0 when
// the file is not mapped or /proc/self/maps cannot be read).
uint64_t dropMappedPages(const std::string& path);

}  // namespace farm
