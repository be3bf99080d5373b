// loadVdb: a region of a grid's voxels into bricks, leaves read only where
// the region needs them (vdb_leaf_reader.h), in slabs along x, in parallel.
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <memory>
#include <vector>

#include "farm/io/vdb_file.h"
#include "farm/io/vdb_grid.h"
#include "farm/io/vdb_leaf_reader.h"

namespace farm {

using namespace vdbfile;

namespace {

// Where the voxels of one 8^3 block of VDB index space (the place of a leaf)
// come from: a leaf's values, or one value for all (a tile's, or the background).
struct Block {
  LeafT* leaf = nullptr;
  float value = 0;
};

// The blocks under a box of VDB index space, x fastest.
class BlockGrid {
 public:
  BlockGrid(vdb::Coord lo, vdb::Coord hi, float background)  // voxels [lo, hi)
      : lo_(blockOf(lo)), dims_(blockOf(hi.offsetBy(-1)) - lo_ + Vec3i{1, 1, 1}) {
    blocks_.assign(size_t(dims_.volume()), Block{nullptr, background});
  }
  static Vec3i blockOf(vdb::Coord c) { return {c.x() >> 3, c.y() >> 3, c.z() >> 3}; }
  static Vec3i blockOf(Vec3i c) { return {c.x >> 3, c.y >> 3, c.z >> 3}; }
  bool contains(Vec3i b) const { return Bounds3i{lo_, lo_ + dims_}.contains(b); }
  Block& at(Vec3i b) { return blocks_[index(b)]; }
  const Block& at(Vec3i b) const { return blocks_[index(b)]; }
  Vec3i lo() const { return lo_; }
  Vec3i dims() const { return dims_; }

 private:
  size_t index(Vec3i b) const {
    return (size_t(b.z - lo_.z) * dims_.y + (b.y - lo_.y)) * dims_.x + (b.x - lo_.x);
  }
  Vec3i lo_, dims_;
  std::vector<Block> blocks_;
};

// The common case: a brick that is exactly a leaf (the origin is a multiple
// of 8) with leaves under all of its padding. The leaf's values are x-major
// (offset x << 6 | y << 3 | z), the brick's x-fastest: for each y an 8 x 8
// transpose, in 4 x 4 blocks of SSE2 registers.
void copyAlignedBrick(const float* const leaf[2][2][2], float* d) {
  constexpr int P = kPaddedSize;
  const float* own = leaf[0][0][0];
  for (int y = 0; y < 8; ++y)
    for (int xb = 0; xb < 8; xb += 4)
      for (int zb = 0; zb < 8; zb += 4) {
#if defined(__SSE2__)
        __m128 r0 = _mm_loadu_ps(own + ((xb + 0) << 6) + (y << 3) + zb);
        __m128 r1 = _mm_loadu_ps(own + ((xb + 1) << 6) + (y << 3) + zb);
        __m128 r2 = _mm_loadu_ps(own + ((xb + 2) << 6) + (y << 3) + zb);
        __m128 r3 = _mm_loadu_ps(own + ((xb + 3) << 6) + (y << 3) + zb);
        _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
        _mm_storeu_ps(d + ((zb + 0) * P + y) * P + xb, r0);
        _mm_storeu_ps(d + ((zb + 1) * P + y) * P + xb, r1);
        _mm_storeu_ps(d + ((zb + 2) * P + y) * P + xb, r2);
        _mm_storeu_ps(d + ((zb + 3) * P + y) * P + xb, r3);
#else
        for (int x = xb; x < xb + 4; ++x)
          for (int z = zb; z < zb + 4; ++z) d[(z * P + y) * P + x] = own[(x << 6) | (y << 3) | z];
#endif
      }
  // The padding: the - faces of the 7 leaves on the + sides.
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 8; ++y) d[(z * P + y) * P + 8] = leaf[0][0][1][(y << 3) | z];
  for (int z = 0; z < 8; ++z)
    for (int x = 0; x < 8; ++x) d[(z * P + 8) * P + x] = leaf[0][1][0][(x << 6) | z];
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) d[(8 * P + y) * P + x] = leaf[1][0][0][(x << 6) | (y << 3)];
  for (int z = 0; z < 8; ++z) d[(z * P + 8) * P + 8] = leaf[0][1][1][z];
  for (int y = 0; y < 8; ++y) d[(8 * P + y) * P + 8] = leaf[1][0][1][y << 3];
  for (int x = 0; x < 8; ++x) d[(8 * P + 8) * P + x] = leaf[1][1][0][x << 6];
  d[(8 * P + 8) * P + 8] = leaf[1][1][1][0];
}

// Leaves no voxel of the region lies in become background tiles (which
// deletes them), so that nothing below reads them.
void dropLeavesOutside(FloatTree& tree, const vdb::CoordBBox& want, float bg) {
  std::vector<vdb::Coord> outside;
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf)
    if (!want.hasOverlap(leaf->getNodeBoundingBox())) outside.push_back(leaf->origin());
  for (const vdb::Coord& c : outside) tree.addTile(1, c, bg, false);
}

// Where every voxel of the region [lo, hi) comes from: tiles (constant blocks
// above the leaf level, inactive ones too when they differ from the
// background), then leaves (all their values, as an accessor reads them: a
// level set's inactive interior too); and the leaves of each x layer of blocks
// (the file stores a node's leaves x-major, so a layer is a few contiguous
// runs of the file).
struct RegionBlocks {
  BlockGrid blocks;
  std::vector<std::vector<LeafT*>> layers;
};

RegionBlocks blocksOf(FloatTree& tree, vdb::Coord lo, vdb::Coord hi, float bg) {
  const vdb::CoordBBox want(lo, hi.offsetBy(-1));
  RegionBlocks rb{BlockGrid(lo, hi, bg), {}};
  auto tile = tree.cbeginValueAll();
  tile.setMaxDepth(FloatTree::ValueAllCIter::LEAF_DEPTH - 1);
  for (; tile; ++tile) {
    const float v = *tile;
    if (v == bg) continue;
    vdb::CoordBBox b;
    tile.getBoundingBox(b);
    b.intersect(want);
    if (b.empty()) continue;
    const Vec3i b0 = BlockGrid::blockOf(b.min()), b1 = BlockGrid::blockOf(b.max());
    for (int z = b0.z; z <= b1.z; ++z)
      for (int y = b0.y; y <= b1.y; ++y)
        for (int x = b0.x; x <= b1.x; ++x) rb.blocks.at({x, y, z}).value = v;
  }
  rb.layers.resize(size_t(rb.blocks.dims().x));
  for (auto leaf = tree.beginLeaf(); leaf; ++leaf) {
    const Vec3i b = BlockGrid::blockOf(leaf->origin());
    if (!rb.blocks.contains(b)) continue;
    rb.blocks.at(b).leaf = leaf.getLeaf();
    rb.layers[size_t(b.x - rb.blocks.lo().x)].push_back(leaf.getLeaf());
  }
  return rb;
}

// A brick's padded box from the (at most 2 x 2 x 2) blocks under it, row by
// row, transposed from the leaf's x-major order (offset x << 6 | y << 3 | z).
// A leaf is read from the file by the first brick that needs it, so its
// values are still in cache for the brick that owns them.
class BrickFiller {
 public:
  BrickFiller(const BlockGrid& blocks, LeafReader& reader, Vec3i origin, float background)
      : blocks_(blocks), reader_(reader), o_(origin), bg_(background),
        aligned_((origin.x & 7) == 0 && (origin.y & 7) == 0 && (origin.z & 7) == 0) {}

  void operator()(Vec3i brick, const Bounds3i& bbox, float* d) const {
    const Vec3i o = o_;
    const Vec3i b0 = BlockGrid::blockOf(o + bbox.lo), b1 = BlockGrid::blockOf(o + bbox.hi - Vec3i{1, 1, 1});
    const float* src[2][2][2] = {};
    float value[2][2][2] = {};
    bool allLeaves = true;
    for (int z = 0; z < 2; ++z)
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x) {
          if (z > b1.z - b0.z || y > b1.y - b0.y || x > b1.x - b0.x) {
            allLeaves = false;
            continue;
          }
          const Block& blk = blocks_.at(b0 + Vec3i{x, y, z});
          src[z][y][x] = blk.leaf ? reader_.values(blk.leaf) : nullptr;
          value[z][y][x] = blk.value;
          allLeaves = allLeaves && blk.leaf;
        }
    if (aligned_ && allLeaves && bbox.extent() == Vec3i{kPaddedSize, kPaddedSize, kPaddedSize}) {
      copyAlignedBrick(src, d);
      return;
    }
    // The row's x runs: up to the end of block b0.x, then the next block.
    const int split = std::min(bbox.hi.x, (b0.x + 1) * 8 - o.x);
    const Vec3i base{brick.x * kBrickSize, brick.y * kBrickSize, brick.z * kBrickSize};
    for (int z = bbox.lo.z; z < bbox.hi.z; ++z)
      for (int y = bbox.lo.y; y < bbox.hi.y; ++y) {
        float* row = d + ((z - base.z) * kPaddedSize + (y - base.y)) * kPaddedSize;  // local x
        const int vy = o.y + y, vz = o.z + z, bz = (vz >> 3) - b0.z, by = (vy >> 3) - b0.y;
        const int yz = ((vy & 7) << 3) | (vz & 7);
        const int runs[3] = {bbox.lo.x, split, bbox.hi.x};
        for (int run = 0; run < 2; ++run) {
          if (const float* p = src[bz][by][run])
            for (int x = runs[run]; x < runs[run + 1]; ++x) row[x - base.x] = p[(((o.x + x) & 7) << 6) | yz];
          else
            std::fill(row + (runs[run] - base.x), row + (runs[run + 1] - base.x), value[bz][by][run]);
        }
      }
  }

  // A brick is written when a leaf or a non-background tile lies under its padded box.
  bool needed(const Bounds3i& bbox) const {
    const Vec3i b0 = BlockGrid::blockOf(o_ + bbox.lo), b1 = BlockGrid::blockOf(o_ + bbox.hi - Vec3i{1, 1, 1});
    for (int z = b0.z; z <= b1.z; ++z)
      for (int y = b0.y; y <= b1.y; ++y)
        for (int x = b0.x; x <= b1.x; ++x) {
          const Block& blk = blocks_.at({x, y, z});
          if (blk.leaf || !(blk.value == bg_)) return true;  // NaN tiles too: they are counted
        }
    return false;
  }

 private:
  const BlockGrid& blocks_;
  LeafReader& reader_;
  Vec3i o_;
  float bg_;
  bool aligned_;
};

// Slabs of bricks along x (the file's major order), each written in
// parallel. Everything runs from high to low indices, so the first brick to
// need a leaf (which reads it from the file) is the brick that owns its
// voxels: the bricks below it only read a face of it, later. After a slab the
// leaf layers no later slab needs are freed (values and topology) and the
// file pages read are dropped.
void writeSlabs(BrickVolume& volume, const Bounds3i& r, Vec3i o, RegionBlocks& rb, LeafReader& reader, float bg) {
  const BrickFiller fill(rb.blocks, reader, o, bg);
  const BrickVolume::BrickWriter write = [&](Vec3i brick, const Bounds3i& bbox, float* d) { fill(brick, bbox, d); };
  FloatTree& tree = reader.tree();
  const Bounds3i bricks = volume.bricksTouching(r);
  std::vector<Vec3i> slab;
  int freeFrom = int(rb.layers.size());  // layers from here up are freed
  for (int bx = bricks.hi.x - 1; bx >= bricks.lo.x; --bx) {
    slab.clear();
    for (int bz = bricks.hi.z - 1; bz >= bricks.lo.z; --bz)
      for (int by = bricks.hi.y - 1; by >= bricks.lo.y; --by) {
        const Bounds3i bbox = volume.paddedRegion({bx, by, bz});
        if (!bbox.empty() && fill.needed(bbox)) slab.push_back({bx, by, bz});
      }
    const int x0 = std::max(bx * kBrickSize, r.lo.x), x1 = std::min(bx * kBrickSize + kPaddedSize, r.hi.x);
    for (int l = ((o.x + x0) >> 3) - rb.blocks.lo().x; l <= ((o.x + x1 - 1) >> 3) - rb.blocks.lo().x; ++l)
      reader.prepare(rb.layers[size_t(l)]);
    volume.writeBricks(slab, write);
    // The next slab (bx - 1) reads voxels up to x = 8 bx: layers above it are done.
    const int keep = ((o.x + bx * kBrickSize) >> 3) - rb.blocks.lo().x;
    for (; freeFrom > keep + 1; --freeFrom) {
      std::vector<LeafT*>& layer = rb.layers[size_t(freeFrom - 1)];
      reader.release(layer);
      for (LeafT* leaf : layer) tree.addTile(1, leaf->origin(), bg, false);  // deletes the leaf
      layer.clear();
    }
    reader.dropPages();
  }
}

std::shared_ptr<BrickVolume> loadBricks(const std::string& path, const std::string& grid, const Bounds3i& region,
                                        const VolumeInfo& info) {
  OpenGrid g = openGrid(path, grid);
  const Placement place = locate(g, path);
  auto volume = std::make_shared<BrickVolume>(info, region);
  const Bounds3i r = volume->loaded();
  if (r.empty()) {
    volume->finalize();
    return volume;
  }
  const Vec3i o = place.origin;
  const vdb::Coord lo = toCoord(o + r.lo), hi = toCoord(o + r.hi);
  // The topology only; leaf values are read when a brick first needs them.
  // (No clip box: OpenVDB prunes a clipped tree, which reads and decompresses
  // every leaf inside it, serially, up front.)
  std::unique_ptr<LeafReader> reader = openLeafReader(path, g);
  g.file.reset();
  const float bg = reader->tree().background();
  dropLeavesOutside(reader->tree(), vdb::CoordBBox(lo, hi.offsetBy(-1)), bg);
  reader->dropPages();
  RegionBlocks blocks = blocksOf(reader->tree(), lo, hi, bg);
  writeSlabs(*volume, r, o, blocks, *reader, bg);
  volume->finalize();
  return volume;
}

}  // namespace

std::shared_ptr<BrickVolume> loadVdb(const std::string& path, const std::string& grid, const Bounds3i& region,
                                     const VolumeInfo& info) {
  return withFileErrors(path, [&] { return loadBricks(path, grid, region, info); });
}

VdbLeafReading vdbLeafReading(const std::string& path, const std::string& grid) {
  return withFileErrors(path, [&] {
    const OpenGrid g = openGrid(path, grid);
    return readsDirectly(path, g.name) ? VdbLeafReading::Direct : VdbLeafReading::OpenVdb;
  });
}

}  // namespace farm
