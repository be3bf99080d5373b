// An OpenVDB file's layout checked against its bytes before OpenVDB reads it.
// OpenVDB trusts the lengths and offsets it reads: a file cut short or a
// foreign file makes it allocate what a length field says (a string of
// gigabytes, a chunk of any size) and report it in its error message. This
// walk reads the same fields without OpenVDB, bounds each by the file's size
// and the grid's own extent, and refuses with one short line that says what is
// wrong:
//   PATH: not an OpenVDB file (it starts with 89 50 4e 47 ...)
//   PATH: not a complete OpenVDB file: grid 't1' ends at byte 472277, the file has 14168 (truncated?)
//   PATH: not a valid OpenVDB file: ... (corrupt?)
// It walks the header, the file's metadata, every grid's descriptor, metadata
// and transform, and the topology of the float grid that will be read; with
// `leafBuffers`, also that grid's leaf buffers (what OpenVDB's delayed loading
// reads later, unchecked). File formats before OpenVDB 3 (file version 222)
// are checked as far as the grid descriptors; an OpenVDB stream (no grid
// offsets, as io::Stream writes to a pipe) is refused.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace farm {

struct VdbLayoutGrid {
  std::string name, type;       // type without OpenVDB's "_HalfFloat" suffix
  bool halfFloat = false, instance = false;
  int64_t gridPos = 0, blockPos = 0, endPos = 0;  // byte offsets in the file
  bool walked = false;     // its topology was walked (the float grid asked for)
  float background = 0;    // the tree's background value, when walked
};

struct VdbLayout {
  uint32_t fileVersion = 0;
  bool hasGridOffsets = true;
  std::vector<VdbLayoutGrid> grids;
};

// `grid`: the float grid whose topology (and leaf buffers) is walked; "" for
// the first float grid. Throws std::runtime_error starting with `path`.
VdbLayout checkVdbLayout(const unsigned char* bytes, size_t size, const std::string& path, const std::string& grid,
                         bool leafBuffers);

// The same on the file at `path` (mapped, so only the pages walked are read).
VdbLayout checkVdbFileLayout(const std::string& path, const std::string& grid, bool leafBuffers);

}  // namespace farm
