#include "worker/decomposition/decomposition.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace worker {

namespace {

size_t brickIndex(Vec3i grid, int x, int y, int z) { return (size_t(z) * grid.y + y) * grid.x + x; }

// Sum of the weights in each slab of `box` perpendicular to `axis`.
std::vector<double> slabWeights(const Bounds3i& box, int axis, Vec3i grid, const std::vector<float>& w,
                                bool unitWeights) {
  const Vec3i e = box.extent();
  std::vector<double> slabs(size_t(e[axis]), 0.0);
  if (box.empty()) return slabs;
  for (int z = box.lo.z; z < box.hi.z; ++z)
    for (int y = box.lo.y; y < box.hi.y; ++y)
      for (int x = box.lo.x; x < box.hi.x; ++x) {
        const int c[3] = {x, y, z};
        slabs[size_t(c[axis] - box.lo[axis])] += unitWeights ? 1.0 : double(w[brickIndex(grid, x, y, z)]);
      }
  return slabs;
}

struct PlaneChoice {
  int plane = 0;
  double error = 0;
};

// The plane in [lo + minCut, lo + maxCut] whose low side weighs closest to
// `target`. Empty slabs make runs of equally good planes; take the middle of
// the run so the cut sits in the gap.
PlaneChoice bestPlane(const std::vector<double>& slabs, int lo, double target, size_t minCut = 0,
                      size_t maxCut = ~size_t(0)) {
  maxCut = std::min(maxCut, slabs.size());
  minCut = std::min(minCut, maxCut);
  // Plane lo + i has the first i slabs on its low side.
  double prefix = 0;
  for (size_t i = 0; i < minCut; ++i) prefix += slabs[i];
  size_t first = minCut;
  double bestError = std::fabs(prefix - target);
  for (size_t i = minCut + 1; i <= maxCut; ++i) {
    prefix += slabs[i - 1];
    const double err = std::fabs(prefix - target);
    if (err < bestError) {
      bestError = err;
      first = i;
    }
  }
  size_t last = first;
  while (last < maxCut && slabs[last] == 0) ++last;
  return {lo + int((first + last) / 2), bestError};
}

}  // namespace

Decomposition Decomposition::build(Vec3i grid, const std::vector<float>& weights, int parts) {
  return build(grid, weights, parts, SplitOptions{});
}

Decomposition Decomposition::build(Vec3i grid, const std::vector<float>& weights, int parts,
                                   const SplitOptions& options) {
  if (parts < 1) throw std::invalid_argument("Decomposition: parts must be >= 1");
  if (grid.x < 1 || grid.y < 1 || grid.z < 1) throw std::invalid_argument("Decomposition: empty brick grid");
  if (weights.size() != size_t(grid.volume()))
    throw std::invalid_argument("Decomposition: one weight per brick expected");
  if (options.reference && (options.reference->parts() != parts || !(options.reference->brickGrid() == grid)))
    throw std::invalid_argument("Decomposition: the reference split has another grid or part count");
  if (!options.leafBlocks.empty()) {
    int sum = 0;
    for (int b : options.leafBlocks) {
      if (b < 1) throw std::invalid_argument("Decomposition: a run of leaves must hold at least one");
      sum += b;
    }
    if (sum != parts) throw std::invalid_argument("Decomposition: the runs of leaves do not add up to the parts");
  }
  if (options.reference && options.reference->leafBlocks() != options.leafBlocks)
    throw std::invalid_argument("Decomposition: the reference split has other runs of leaves");
  Decomposition d;
  d.grid_ = grid;
  d.blocks_ = options.leafBlocks;
  d.boxes_.resize(size_t(parts));
  d.leafWeights_.assign(size_t(parts), 0.0);
  int nextLeaf = 0;
  d.split({{0, 0, 0}, grid}, parts, weights, options, nextLeaf);
  for (int leaf = 0; leaf < parts; ++leaf) {
    const Bounds3i& b = d.boxes_[size_t(leaf)];
    double sum = 0;
    for (int z = b.lo.z; z < b.hi.z; ++z)
      for (int y = b.lo.y; y < b.hi.y; ++y)
        for (int x = b.lo.x; x < b.hi.x; ++x) sum += weights[brickIndex(grid, x, y, z)];
    d.leafWeights_[size_t(leaf)] = sum;
  }
  return d;
}

Decomposition Decomposition::build(Vec3i grid, const std::vector<std::pair<Vec3i, float>>& sparse, int parts) {
  std::vector<float> dense(size_t(std::max<int64_t>(grid.volume(), 0)), 0.0f);
  const Bounds3i all{{0, 0, 0}, grid};
  for (const auto& [b, w] : sparse) {
    if (!all.contains(b)) throw std::invalid_argument("Decomposition: brick " + b.toString() + " outside the grid");
    dense[brickIndex(grid, b.x, b.y, b.z)] += w;
  }
  return build(grid, dense, parts);
}

int Decomposition::split(const Bounds3i& box, int parts, const std::vector<float>& weights,
                         const SplitOptions& options, int& nextLeaf) {
  const int id = int(nodes_.size());
  nodes_.push_back({});
  nodes_[size_t(id)].box = box;
  nodes_[size_t(id)].parts = parts;
  if (parts == 1) {
    nodes_[size_t(id)].leaf = nextLeaf;
    boxes_[size_t(nextLeaf)] = box;
    ++nextLeaf;
    return id;
  }
  // floor(P/2) ranks take the low side, ceil(P/2) the high side (or the run
  // boundary nearest that): cut the weight in the same ratio. A weightless
  // box is cut by brick count instead.
  const int lowParts = this->lowParts(nextLeaf, parts);
  const Vec3i e = box.extent();
  double total = 0;
  for (double s : slabWeights(box, 0, grid_, weights, false)) total += s;
  const bool unit = total <= 0;
  if (unit) total = double(box.volume());
  const double target = total * lowParts / parts;

  int axis = 0;
  PlaneChoice choice{box.empty() ? box.lo.x : box.hi.x, total};
  const Node* ref = options.reference && parts > options.freeParts ? &options.reference->nodes_[size_t(id)] : nullptr;
  if (ref) {
    // Node ids agree: both trees are built in the same order for the same parts.
    axis = ref->axis;
    choice.plane = ref->plane;
  } else {
    // Axes by preference: the longest first (among nearly equally balanced
    // cuts compact boxes have smaller screen footprints to composite), or the
    // one the view runs along most nearly.
    int axes[3] = {0, 1, 2};
    double tolerance = 0.01;
    if (options.alignToView) {
      const Vec3f centre = (toFloat(box.lo) + toFloat(box.hi)) * 0.5f;
      const Vec3f view = (centre - options.eye) * options.brickSize;
      std::stable_sort(axes, axes + 3, [&](int a, int b) { return std::fabs(view[a]) < std::fabs(view[b]); });
      // Alignment matters more than a few percent of balance, which the next
      // frame's measured times correct anyway.
      tolerance = 0.05;
    } else {
      std::stable_sort(axes, axes + 3, [&](int a, int b) { return e[a] > e[b]; });
    }
    for (int a : axes) {
      if (e[a] < 2) continue;
      const PlaneChoice c = bestPlane(slabWeights(box, a, grid_, weights, unit), box.lo[a], target);
      if (c.error < choice.error - tolerance * total) {
        choice = c;
        axis = a;
      }
    }
    if (choice.error >= total && !box.empty()) {
      // Nothing to split (one brick): the low side keeps it, the high side is empty.
      axis = axes[0];
      choice.plane = box.hi[axis];
    }
  }
  Bounds3i lowBox = box, highBox = box;
  lowBox.hi[axis] = choice.plane;
  highBox.lo[axis] = choice.plane;
  const int low = split(lowBox, lowParts, weights, options, nextLeaf);
  const int high = split(highBox, parts - lowParts, weights, options, nextLeaf);
  Node& n = nodes_[size_t(id)];
  n.axis = axis;
  n.plane = choice.plane;
  n.low = low;
  n.high = high;
  return id;
}

int Decomposition::lowParts(int first, int parts) const {
  int best = parts / 2;
  bool found = false;
  int edge = 0;
  for (int b : blocks_) {
    edge += b;
    if (edge <= first || edge >= first + parts) continue;
    const int low = edge - first;
    if (!found || std::abs(2 * low - parts) < std::abs(2 * best - parts)) best = low, found = true;
  }
  return best;
}

const Decomposition::Node& Decomposition::ancestorWithin(int leaf, int parts) const {
  const Node* n = &nodes_.front();
  while (n->leaf < 0 && n->parts > parts) {
    const Node& low = nodes_[size_t(n->low)];
    n = leaf < firstLeaf(low) + low.parts ? &low : &nodes_[size_t(n->high)];
  }
  return *n;
}

// Leaves are numbered depth first, the low child's first: a node's leaves are
// firstLeaf(node) .. firstLeaf(node) + node.parts - 1.
int Decomposition::firstLeaf(const Node& node) const {
  const Node* m = &node;
  while (m->leaf < 0) m = &nodes_[size_t(m->low)];
  return m->leaf;
}

std::vector<int> Decomposition::visibilityOrder(Vec3f eye) const {
  std::vector<int> order;
  order.reserve(boxes_.size());
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const Node& n = nodes_[size_t(stack.back())];
    stack.pop_back();
    if (n.leaf >= 0) {
      order.push_back(n.leaf);
      continue;
    }
    const bool eyeLow = eye[n.axis] < float(n.plane);
    // Push the far child first so the near one is visited first.
    stack.push_back(eyeLow ? n.high : n.low);
    stack.push_back(eyeLow ? n.low : n.high);
  }
  return order;
}

Vec3f worldToBrickCoords(Vec3f world, const farm::VolumeInfo& info) {
  const Vec3f index = world / info.spacing + toFloat(info.dims - Vec3i{1, 1, 1}) * 0.5f;
  return index / float(farm::kBrickSize);
}

Bounds3i voxelRegion(const Bounds3i& brickBox, const farm::VolumeInfo& info, int ghostVoxels) {
  if (brickBox.empty()) return {};
  const int s = farm::kBrickSize;
  const Bounds3i voxels{{brickBox.lo.x * s, brickBox.lo.y * s, brickBox.lo.z * s},
                        {brickBox.hi.x * s, brickBox.hi.y * s, brickBox.hi.z * s}};
  return voxels.grown(ghostVoxels).intersect(info.voxelBounds());
}

}  // namespace worker
