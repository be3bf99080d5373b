// Inside farm/io: where a load of bricks (vdb_loader.cpp) gets the values of
// a grid's leaves. Two readers: straight from the mapped file with OpenVDB's
// decoder, in parallel, on any thread (DirectLeafReader, an io::Archive: the
// common case), or OpenVDB's own reader of the whole grid for files the direct
// one does not take (formats before OpenVDB 3, instanced and multi-pass grids).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "farm/io/vdb_grid.h"

namespace farm::vdbfile {

// Where a load gets the values of its leaves (x-major, LeafT's order), one
// layer of blocks at a time: prepare, values (from any thread), release.
class LeafReader {
 public:
  virtual ~LeafReader() = default;
  virtual FloatTree& tree() = 0;
  virtual void prepare(const std::vector<LeafT*>& leaves) { (void)leaves; }
  virtual const float* values(LeafT* leaf) = 0;
  virtual void release(const std::vector<LeafT*>& leaves) { (void)leaves; }
  virtual void dropPages() = 0;
};

// The direct reader when it takes the file, else OpenVDB's. Every leaf chunk
// is checked against the file first (vdb_layout.h): OpenVDB and Blosc read a
// chunk as far as its own header says.
std::unique_ptr<LeafReader> openLeafReader(const std::string& path, OpenGrid& g);

// Whether the direct reader takes the grid `name` of the file.
bool readsDirectly(const std::string& path, const std::string& name);

}  // namespace farm::vdbfile
