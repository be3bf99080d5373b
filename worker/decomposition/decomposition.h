// Data decomposition of a render group: a k-d split of the brick grid into one
// convex box per rank, balanced by per-brick work estimates, and the tree kept
// for front-to-back visibility ordering (docs/compositing.md, "Decomposition").
//
// Boxes are in brick coordinates (half-open Bounds3i), tile the whole brick
// grid without gaps or overlap, and are cut only on brick boundaries. A box may
// be empty (more ranks than occupied bricks): its rank renders nothing but still
// takes part in compositing. No MPI here: every rank builds the same tree from
// the same inputs.
#pragma once

#include <utility>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/core/vec.h"
#include "farm/volume/brick_volume.h"

namespace worker {

using farm::Bounds3i;
using farm::Vec3f;
using farm::Vec3i;

class Decomposition;

// How the planes of a k-d split are chosen beyond balancing the weights.
struct SplitOptions {
  // Cut each node on the axis the view runs along most nearly (the plane
  // normal most nearly perpendicular to the line from the eye to the node's
  // centre): boxes then lie beside each other on screen rather than behind
  // each other, so no box renders what a box in front of it hides (sort-last
  // loses early ray termination across boxes). Brick coordinates; `brickSize`
  // is the world size of a brick, for anisotropic voxels.
  bool alignToView = false;
  Vec3f eye{0, 0, 0};
  Vec3f brickSize{1, 1, 1};
  // Keep the top of `reference` (a split into as many parts): a node of more
  // than `freeParts` parts keeps its reference axis and plane (so its box is
  // the reference box), a smaller one is split anew. The ranks of a node of
  // at most `freeParts` parts may then share its reference box out in any way
  // among themselves: each holds that box, not just its own leaf.
  const Decomposition* reference = nullptr;
  int freeParts = 0;
  // Sizes of consecutive runs of leaves that must each be a subtree (the
  // ranks of one node: a node then composites its ranks into one layer
  // before the nodes are composited). A node of the tree whose leaves span
  // runs is cut at the run boundary nearest its middle. Empty: no runs.
  std::vector<int> leafBlocks;
};

class Decomposition {
 public:
  struct Node {
    int axis = -1;     // split axis (0, 1, 2); -1 for a leaf
    int plane = 0;     // split plane in brick coordinates: low child has [lo, plane)
    int low = -1;      // child node indices
    int high = -1;
    int leaf = -1;     // leaf (= rank in the group) index, for leaves
    int parts = 1;     // leaves below this node
    Bounds3i box;      // brick box of this node
  };

  // weights: one per brick of the grid, index (z * grid.y + y) * grid.x + x.
  static Decomposition build(Vec3i brickGrid, const std::vector<float>& weights, int parts);
  static Decomposition build(Vec3i brickGrid, const std::vector<float>& weights, int parts,
                             const SplitOptions& options);
  // Sparse weights: bricks not listed weigh zero.
  static Decomposition build(Vec3i brickGrid, const std::vector<std::pair<Vec3i, float>>& weights,
                             int parts);

  int parts() const { return int(boxes_.size()); }
  Vec3i brickGrid() const { return grid_; }
  const Bounds3i& box(int leaf) const { return boxes_[size_t(leaf)]; }
  const std::vector<Bounds3i>& boxes() const { return boxes_; }
  // The node that holds `leaf` and has at most `parts` parts, highest first: the
  // region the leaf's rank must hold to take any box below it (the root
  // for parts >= this->parts(), the leaf itself for parts <= 1).
  const Node& ancestorWithin(int leaf, int parts) const;
  // Sum of the weights in each leaf's box.
  const std::vector<double>& leafWeights() const { return leafWeights_; }
  const std::vector<Node>& nodes() const { return nodes_; }
  // The runs of leaves it was built with (SplitOptions::leafBlocks).
  const std::vector<int>& leafBlocks() const { return blocks_; }

  // Leaf indices front to back for a perspective eye at `eye` (brick
  // coordinates, see worldToBrickCoords). At every node the child on the eye's
  // side of the plane comes first; for convex boxes of a k-d split that is a
  // correct visibility order for every ray from the eye.
  std::vector<int> visibilityOrder(Vec3f eye) const;

 private:
  int split(const Bounds3i& box, int parts, const std::vector<float>& weights, const SplitOptions& options,
            int& nextLeaf);
  int firstLeaf(const Node& node) const;
  int lowParts(int firstLeaf, int parts) const;
  Vec3i grid_;
  std::vector<int> blocks_;
  std::vector<Node> nodes_;
  std::vector<Bounds3i> boxes_;
  std::vector<double> leafWeights_;
};

// A world-space point (the camera's eye) in brick coordinates of `info`:
// world = (index - (dims - 1) / 2) * spacing, brick = index / kBrickSize.
Vec3f worldToBrickCoords(Vec3f world, const farm::VolumeInfo& info);

// The voxels a rank must load for its brick box: the box in voxels, widened by
// `ghostVoxels` on every side, clamped to the volume. Empty for an empty box.
Bounds3i voxelRegion(const Bounds3i& brickBox, const farm::VolumeInfo& info, int ghostVoxels);

}  // namespace worker
