// The sampler's storage: a scalar volume as a pool of padded bricks.
//
// Voxels live at integer index coordinates 0..dims-1; the volume is the
// vertex-centred box [0, dims-1] in index space, dims * spacing in world units.
// The index space is cut into bricks of kBrickSize^3 voxels (the size of an
// OpenVDB leaf node). A stored brick holds kPaddedSize^3 values: its own voxels
// plus one more on each + side, so that the trilinear cell at any point whose
// floor lies in the brick is read from that brick alone. Bricks whose padded
// region is all background are not stored: they read as the background value.
// Measured (STACK.md): a padded brick pool samples ~3x faster than VDB accessors,
// so VDB is the file format and the brick finder, this is the sampler.
//
// A BrickVolume may hold only part of the volume (a rank's box plus a ghost
// layer): `loaded()` says which voxels are present. Outside it values read as
// background, so callers only sample where their ghost layer covers.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"

namespace farm {

class GradientBricks;

constexpr int kBrickSize = 8;
constexpr int kPaddedSize = kBrickSize + 1;
constexpr int kPaddedVoxels = kPaddedSize * kPaddedSize * kPaddedSize;

// How a volume's values map to the transfer function's [0, 1]:
// x = (v - lo) * invSpan. Subtracting first keeps the sign of v - lo exact, so
// a value below the range never rounds into it (that is how empty space stays
// empty, see VolumeInfo).
struct Normalisation {
  float lo = 0, invSpan = 1;
  float operator()(float v) const { return (v - lo) * invSpan; }
};

// What is known of a volume without its voxels: enough to build cameras, the
// transfer-function normalisation and the decomposition on every rank alike.
//
// Extent: voxel i covers [i - 1/2, i + 1/2] on each axis (cell-centred, as in
// OpenVDB), so the volume is the box [-1/2, dims - 1/2] in index space, one
// voxel thick for a one-voxel slab. Values are reconstructed between voxel
// centres and clamped to the nearest voxel centre in the outer half voxel.
//
// Value range and empty space: [valueMin, valueMax] is the range of the data
// voxels (never NaN or Inf). A normalised value outside [0, 1] (beyond a
// rounding slack) has no opacity: so a background outside the range, e.g. the
// threshold of a thresholded import, is empty space whatever the transfer
// function. A flat range [v, v] is widened so that v maps to 1/2 and the
// background (when it differs) to -1/2 or 3/2: empty.
struct VolumeInfo {
  std::string name;
  Vec3i dims{1, 1, 1};           // voxels per axis of the whole volume
  Vec3f spacing{1, 1, 1};        // world size of one voxel per axis
  float valueMin = 0, valueMax = 1;  // value range of the data voxels (normalisation)
  float background = 0;          // value of voxels that are not stored

  Vec3i brickGrid() const {
    return {(dims.x + kBrickSize - 1) / kBrickSize, (dims.y + kBrickSize - 1) / kBrickSize,
            (dims.z + kBrickSize - 1) / kBrickSize};
  }
  Bounds3i voxelBounds() const { return {{0, 0, 0}, dims}; }
  // The volume's extent in index space: [-1/2, dims - 1/2].
  Bounds3f indexDomain() const { return {Vec3f{-0.5f, -0.5f, -0.5f}, toFloat(dims) - Vec3f{0.5f, 0.5f, 0.5f}}; }
  // The part of the index domain whose samples a box of bricks owns: the
  // bricks' voxels, plus the outer half voxel where the box reaches a face.
  Bounds3f sampleRegion(const Bounds3i& bricks) const;
  // World-space extent (dims * spacing), centred at the origin.
  Bounds3f worldBounds() const;
  // World position of voxel (0, 0, 0)'s centre: p_world = voxelZeroWorld() + p_index * spacing.
  Vec3f voxelZeroWorld() const { return toFloat(dims - Vec3i{1, 1, 1}) * spacing * -0.5f; }
  // The smallest voxel edge: "one voxel" for step sizes and opacity correction.
  float unitLength() const { return minComponent(spacing); }
  // Value -> normalised value (see above for flat ranges).
  Normalisation normalisation() const;
  float normalise(float v) const { return normalisation()(v); }
};

class BrickVolume {
 public:
  BrickVolume(VolumeInfo info, Bounds3i loaded);
  ~BrickVolume();
  BrickVolume(const BrickVolume&) = delete;
  BrickVolume& operator=(const BrickVolume&) = delete;

  const VolumeInfo& info() const { return info_; }
  const Bounds3i& loaded() const { return loaded_; }
  Vec3i brickGrid() const { return grid_; }

  // -1 when the brick is not stored (reads as background).
  int32_t brickId(Vec3i b) const {
    return index_[(size_t(b.z) * grid_.y + b.y) * grid_.x + b.x];
  }
  int32_t brickId(int bx, int by, int bz) const { return brickId({bx, by, bz}); }
  const float* brickData(int32_t id) const { return pool_ + size_t(id) * kPaddedVoxels; }
  // For vector code: the pool (brick id i at i * kPaddedVoxels; null when
  // nothing is stored) and the brick ids of the grid, x fastest.
  const float* pool() const { return count_ == 0 ? nullptr : pool_; }
  const int32_t* brickIds() const { return index_.data(); }
  // Value range over the brick's padded region (what trilinear can produce in it).
  float brickMin(int32_t id) const { return range_[2 * size_t(id)]; }
  float brickMax(int32_t id) const { return range_[2 * size_t(id) + 1]; }
  // What the trilinear (or nearest) cells up to `reach` voxels (1 to
  // kBrickSize) beyond brick cell b's own cells read from the padded bricks
  // (stored or not; those not stored read as the background): the range of a
  // pre-integrated piece's two ends when its midpoint's cell lies in b and
  // its ends reach no further. Per axis the cells [8 b - reach, 8 b + 7 +
  // reach] read the corners [8 - reach, 8] of the brick below, all of b's and
  // [0, reach] of the brick above; at reach kBrickSize that is the range over
  // b and its 26 neighbours. One table per reach, computed once on first use
  // (only pre-integration asks) and kept with the step.
  void reachRange(Vec3i b, int reach, float& lo, float& hi) const;
  size_t storedBricks() const { return count_; }
  // The bricks, their tables and, once built, the reach tables and the gradient channel.
  size_t memoryBytes() const;

  // The gradient channel (gradient_bricks.h), kept with the step: built per
  // brick on first need. Only shaded frames with the precomputed gradient
  // ask for it, for the bricks they shade, before their march:
  // buildGradients adds the bricks of `bricks` not built yet (in parallel;
  // callers are serialised) and returns how many it computed;
  // gradientChannel() is the channel as built so far (what a march reads);
  // gradients() builds every brick first (the whole channel).
  size_t buildGradients(const std::vector<Vec3i>& bricks) const;
  const GradientBricks& gradientChannel() const;
  const GradientBricks& gradients() const;

  // Voxel value at an integer index (background where not stored).
  float voxel(Vec3i p) const;

  // Occupied bricks: stored and with a voxel that differs from background.
  std::vector<Vec3i> occupiedBricks() const;

  // The bricks whose padded region meets the voxel box `voxels` (clipped to
  // the grid): a voxel on a brick's - face is also the padding of the brick
  // below it on that axis.
  Bounds3i bricksTouching(const Bounds3i& voxels) const;
  // The voxels of brick b's padded region that are loaded.
  Bounds3i paddedRegion(Vec3i b) const;

  // --- building ---------------------------------------------------------
  // Writes voxel p (must lie in loaded()). Non-finite values are replaced by
  // the background and counted, so no NaN or Inf ever reaches a ray.
  void setVoxel(Vec3i p, float v);
  // Computes brick ranges after setVoxel (bricks written by writeBricks have
  // theirs already); call once after the last setVoxel.
  void finalize();
  uint64_t nonFiniteVoxels() const { return nonFinite_; }

  // The fast way to build: whole bricks at once, in parallel. `write(b, box, dst)`
  // writes the voxels of `box` (a part of b's padded region, in voxel indices)
  // into dst[(lz * kPaddedSize + ly) * kPaddedSize + lx], l = voxel - kBrickSize * b;
  // the rest of dst holds the brick's previous values (the background for a
  // brick not stored yet). Each brick of `bricks` (distinct) is written once,
  // by one thread, straight into the pool. As with setVoxel, non-finite values
  // become the background (counted once per voxel, in the brick that owns it)
  // and a brick that comes out all background is not stored. Its range is
  // computed here.
  using BrickWriter = std::function<void(Vec3i brick, const Bounds3i& box, float* dst)>;
  void writeBricks(const std::vector<Vec3i>& bricks, const BrickWriter& write, const Bounds3i& region);
  void writeBricks(const std::vector<Vec3i>& bricks, const BrickWriter& write) { writeBricks(bricks, write, loaded_); }

  // Fills the loaded region (intersected with `region`) from a function of the
  // voxel index. Values equal to the background stay unstored, so empty space
  // stays sparse. `rows(y, z, x0, x1, out)` writes the values of voxels x0..x1-1
  // of row (y, z) to out[0 .. x1-x0): the fast form, one call per brick row.
  using RowFunction = std::function<void(int y, int z, int x0, int x1, float* out)>;
  void fillRows(const RowFunction& rows, Bounds3i region);
  void fill(const std::function<float(int, int, int)>& value, Bounds3i region);
  void fill(const std::function<float(int, int, int)>& value) { fill(value, loaded_); }

 private:
  size_t gridIndex(Vec3i b) const { return (size_t(b.z) * grid_.y + b.y) * grid_.x + b.x; }
  float* writableBrick(Vec3i b);
  void reserveBricks(size_t bricks);
  void removeBricks(std::vector<int32_t> ids);
  VolumeInfo info_;
  Bounds3i loaded_;
  Vec3i grid_;
  std::vector<int32_t> index_;
  // The pool: one allocation for every brick the region can touch, so loading
  // never copies it; pages are only touched as bricks are written.
  float* pool_ = nullptr;
  size_t count_ = 0, capacity_ = 0;
  std::vector<uint32_t> gridIndexOf_;  // per stored brick: its index_ slot
  std::vector<float> range_;
  bool rangesStale_ = false;  // setVoxel wrote since the last finalize
  mutable std::once_flag reachOnce_[kBrickSize];
  mutable std::vector<float> reach_[kBrickSize];  // per reach - 1: min, max per brick cell of the grid
  mutable std::atomic<size_t> reachBytes_{0};     // read by memoryBytes() while a frame may build them
  mutable std::once_flag gradientsOnce_;
  mutable std::mutex gradientsBuild_;  // one build at a time
  mutable std::unique_ptr<GradientBricks> gradients_;
  mutable std::atomic<size_t> gradientBytes_{0};  // read by memoryBytes() while a frame may build them
  uint64_t nonFinite_ = 0;
};

using BrickVolumePtr = std::shared_ptr<const BrickVolume>;

}  // namespace farm
