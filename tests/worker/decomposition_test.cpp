// The k-d decomposition: tiling, balance, visibility order, voxel regions;
// splits per view (aligned with it, under a fixed top, balanced by a cost
// model that learns from measured times).
#include "worker/decomposition/decomposition.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "worker/decomposition/view_balancer.h"

using namespace worker;
using farm::length;
using farm::normalize;
using farm::toFloat;

namespace {

std::vector<float> sphereWeights(Vec3i g, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.5f, 1.5f);
  std::vector<float> w(size_t(g.volume()), 0.0f);
  const Vec3f c = toFloat(g) * 0.5f;
  for (int z = 0; z < g.z; ++z)
    for (int y = 0; y < g.y; ++y)
      for (int x = 0; x < g.x; ++x)
        if (length(Vec3f(x + 0.5f, y + 0.5f, z + 0.5f) - c) < 0.45f * float(std::min({g.x, g.y, g.z})))
          w[(size_t(z) * g.y + y) * g.x + x] = u(rng);
  return w;
}

void expectTiling(const Decomposition& d) {
  const Vec3i g = d.brickGrid();
  std::vector<int> cover(size_t(g.volume()), 0);
  for (const Bounds3i& b : d.boxes()) {
    if (b.empty()) continue;
    EXPECT_TRUE(b.lo.x >= 0 && b.lo.y >= 0 && b.lo.z >= 0 && b.hi.x <= g.x && b.hi.y <= g.y && b.hi.z <= g.z)
        << b.toString();
    for (int z = b.lo.z; z < b.hi.z; ++z)
      for (int y = b.lo.y; y < b.hi.y; ++y)
        for (int x = b.lo.x; x < b.hi.x; ++x) ++cover[(size_t(z) * g.y + y) * g.x + x];
  }
  for (int c : cover) ASSERT_EQ(c, 1) << "every brick in exactly one box";
}

// Entry distance of a ray into a box (slab method), +inf if missed.
float entry(const Bounds3i& b, Vec3f o, Vec3f dir) {
  float t0 = 0, t1 = std::numeric_limits<float>::infinity();
  for (int a = 0; a < 3; ++a) {
    const float inv = 1.0f / dir[a];
    float tn = (float(b.lo[a]) - o[a]) * inv, tf = (float(b.hi[a]) - o[a]) * inv;
    if (tn > tf) std::swap(tn, tf);
    t0 = std::max(t0, tn);
    t1 = std::min(t1, tf);
  }
  return t0 < t1 - 1e-4f ? t0 : std::numeric_limits<float>::infinity();
}

void expectVisibilityOrder(const Decomposition& d, Vec3f eye, std::mt19937& rng) {
  const std::vector<int> order = d.visibilityOrder(eye);
  ASSERT_EQ(int(order.size()), d.parts());
  std::vector<int> rankOf(order.size(), -1);
  for (size_t i = 0; i < order.size(); ++i) rankOf[size_t(order[i])] = int(i);
  for (int r : rankOf) ASSERT_GE(r, 0) << "order is a permutation";

  // Brute force 1: along random rays, the boxes sorted by entry depth must
  // appear in the same order in the visibility order.
  std::normal_distribution<float> n(0, 1);
  for (int ray = 0; ray < 200; ++ray) {
    const Vec3f dir = normalize({n(rng), n(rng), n(rng)});
    std::vector<std::pair<float, int>> hits;
    for (int leaf = 0; leaf < d.parts(); ++leaf) {
      if (d.box(leaf).empty()) continue;
      const float t = entry(d.box(leaf), eye, dir);
      if (std::isfinite(t)) hits.push_back({t, leaf});
    }
    std::sort(hits.begin(), hits.end());
    for (size_t i = 1; i < hits.size(); ++i)
      ASSERT_LT(rankOf[size_t(hits[i - 1].second)], rankOf[size_t(hits[i].second)])
          << "eye " << eye.toString() << " dir " << dir.toString();
  }
  // Brute force 2: of two boxes sharing a face, the one on the eye's side of
  // the face comes first.
  for (int i = 0; i < d.parts(); ++i)
    for (int j = 0; j < d.parts(); ++j) {
      const Bounds3i &a = d.box(i), &b = d.box(j);
      if (i == j || a.empty() || b.empty()) continue;
      for (int ax = 0; ax < 3; ++ax) {
        if (a.hi[ax] != b.lo[ax]) continue;
        bool overlap = true;
        for (int o = 0; o < 3; ++o)
          if (o != ax && (a.hi[o] <= b.lo[o] || b.hi[o] <= a.lo[o])) overlap = false;
        if (!overlap || eye[ax] == float(a.hi[ax])) continue;
        if (eye[ax] < float(a.hi[ax]))
          EXPECT_LT(rankOf[size_t(i)], rankOf[size_t(j)]);
        else
          EXPECT_GT(rankOf[size_t(i)], rankOf[size_t(j)]);
      }
    }
}

}  // namespace

TEST(Decomposition, TilesTheGridForAnyRankCount) {
  std::mt19937 rng(1);
  for (Vec3i g : {Vec3i{7, 5, 3}, Vec3i{16, 16, 16}, Vec3i{1, 1, 1}, Vec3i{3, 1, 1}, Vec3i{32, 8, 20}})
    for (int p : {1, 2, 3, 4, 5, 6, 7, 8, 9, 13, 20, 64, 200}) {
      const Decomposition d = Decomposition::build(g, sphereWeights(g, rng), p);
      EXPECT_EQ(d.parts(), p);
      expectTiling(d);
    }
}

TEST(Decomposition, BalancesWeights) {
  std::mt19937 rng(2);
  const Vec3i g{32, 32, 32};
  const std::vector<float> w = sphereWeights(g, rng);
  double total = 0;
  for (float v : w) total += v;
  for (int p = 2; p <= 9; ++p) {
    const Decomposition d = Decomposition::build(g, w, p);
    const double worst = *std::max_element(d.leafWeights().begin(), d.leafWeights().end());
    EXPECT_LE(worst, 1.15 * total / p) << "P = " << p;
  }
  // P = 3 cuts the weight 1 : 2 at the root.
  const Decomposition d3 = Decomposition::build(g, w, 3);
  EXPECT_NEAR(d3.leafWeights()[0] / total, 1.0 / 3, 0.03);
}

TEST(Decomposition, MoreRanksThanOccupiedBricks) {
  const Vec3i g{6, 4, 2};
  const std::vector<std::pair<Vec3i, float>> sparse = {{{1, 1, 0}, 1.0f}, {{4, 2, 1}, 1.0f}, {{5, 3, 1}, 1.0f}};
  for (int p : {3, 5, 9, 48, 60}) {
    const Decomposition d = Decomposition::build(g, sparse, p);
    expectTiling(d);
    int withWork = 0;
    for (double v : d.leafWeights()) {
      EXPECT_LE(v, 1.0) << "each occupied brick in its own box, P = " << p;
      withWork += v > 0;
    }
    EXPECT_EQ(withWork, 3);
  }
  const Decomposition one = Decomposition::build({1, 1, 1}, std::vector<float>{1.0f}, 4);
  int empties = 0;
  for (const Bounds3i& b : one.boxes()) empties += b.empty();
  EXPECT_EQ(empties, 3);
}

TEST(Decomposition, VisibilityOrderMatchesBruteForceDepth) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.5f, 2.5f);
  for (Vec3i g : {Vec3i{16, 12, 8}, Vec3i{5, 5, 5}, Vec3i{9, 2, 3}})
    for (int p : {1, 2, 3, 4, 5, 6, 7, 8, 9, 17, 40}) {
      const Decomposition d = Decomposition::build(g, sphereWeights(g, rng), p);
      for (int e = 0; e < 30; ++e) {
        // Eyes inside and around the grid, some far away.
        Vec3f eye{u(rng) * g.x, u(rng) * g.y, u(rng) * g.z};
        if (e % 5 == 0) eye = eye * 20.0f;
        expectVisibilityOrder(d, eye, rng);
      }
      // Eye exactly on split planes (views along a plane).
      expectVisibilityOrder(d, toFloat(g) * 0.5f + Vec3f(0, 0, 100), rng);
    }
}

// Runs of leaves (the ranks of a node) are subtrees: one node of the tree has
// exactly a run's leaves, so for every eye the run's boxes are consecutive in
// the visibility order (one layer the node composites first). Per-view splits
// of such a reference keep its shape.
TEST(SplitOptions, RunsOfLeavesAreSubtrees) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> u(-1.5f, 2.5f);
  const Vec3i g{16, 12, 8};
  const std::vector<float> w = sphereWeights(g, rng);
  for (const std::vector<int>& runs : std::vector<std::vector<int>>{{2, 2}, {3, 1}, {1, 3}, {1, 1, 1}, {2, 1, 3}, {4, 4, 4, 1}, {5}}) {
    int parts = 0;
    for (int r : runs) parts += r;
    SplitOptions o;
    o.leafBlocks = runs;
    const Decomposition d = Decomposition::build(g, w, parts, o);
    expectTiling(d);
    EXPECT_EQ(d.leafBlocks(), runs);
    int first = 0;
    for (int r : runs) {
      // The node of at most r parts above the run's first leaf has r parts and holds its last leaf too.
      const Decomposition::Node &top = d.ancestorWithin(first, r), &bottom = d.ancestorWithin(first + r - 1, r);
      EXPECT_EQ(top.parts, r) << "run of " << r << " from leaf " << first;
      EXPECT_EQ(&top, &bottom) << "run of " << r << " from leaf " << first;
      for (int e = 0; e < 20; ++e) {
        const std::vector<int> order = d.visibilityOrder({u(rng) * g.x, u(rng) * g.y, u(rng) * g.z});
        std::vector<int> at;
        for (int i = 0; i < parts; ++i)
          if (order[size_t(i)] >= first && order[size_t(i)] < first + r) at.push_back(i);
        EXPECT_EQ(at.back() - at.front() + 1, r) << "run from leaf " << first << " is one layer";
      }
      first += r;
    }
    // Split per view with this reference: the same runs, the same tree shape.
    o.reference = &d;
    o.freeParts = parts;
    o.alignToView = true;
    o.eye = {8, -300, 4};
    const Decomposition view = Decomposition::build(g, w, parts, o);
    for (size_t i = 0; i < view.nodes().size(); ++i) EXPECT_EQ(view.nodes()[i].parts, d.nodes()[i].parts);
  }
  SplitOptions bad;
  bad.leafBlocks = {2, 1};
  EXPECT_THROW(Decomposition::build(g, w, 4, bad), std::invalid_argument);
}

TEST(Decomposition, VoxelRegionAddsGhostAndClamps) {
  farm::VolumeInfo info;
  info.dims = {20, 20, 20};  // bricks 3 x 3 x 3, the last one partial
  EXPECT_EQ(voxelRegion({{1, 0, 0}, {2, 1, 1}}, info, 1), Bounds3i({7, 0, 0}, {17, 9, 9}));
  EXPECT_EQ(voxelRegion({{2, 2, 2}, {3, 3, 3}}, info, 2), Bounds3i({14, 14, 14}, {20, 20, 20}));
  EXPECT_TRUE(voxelRegion({{2, 2, 2}, {2, 3, 3}}, info, 1).empty());
}

TEST(Decomposition, WorldToBrickCoordinates) {
  farm::VolumeInfo info;
  info.dims = {17, 33, 9};
  info.spacing = {1, 0.5f, 2};
  const farm::Bounds3f w = info.worldBounds();
  const Vec3f lo = worldToBrickCoords(w.lo, info), hi = worldToBrickCoords(w.hi, info);
  // The extent is cell-centred: index -1/2 to dims - 1/2.
  EXPECT_NEAR(lo.x, -0.5f / 8, 1e-5);
  EXPECT_NEAR(lo.y, -0.5f / 8, 1e-5);
  EXPECT_NEAR(lo.z, -0.5f / 8, 1e-5);
  EXPECT_NEAR(hi.x, 16.5f / 8, 1e-5);
  EXPECT_NEAR(hi.y, 32.5f / 8, 1e-5);
  EXPECT_NEAR(hi.z, 8.5f / 8, 1e-5);
  const Vec3f zero = worldToBrickCoords(info.voxelZeroWorld(), info);
  EXPECT_NEAR(zero.x, 0, 1e-5);
  EXPECT_NEAR(zero.z, 0, 1e-5);
}

// --- splits per view (SplitOptions, ViewBalancer) ---------------------------

namespace {

farm::VolumeInfo cubeInfo(int voxels) {
  farm::VolumeInfo info;
  info.dims = {voxels, voxels, voxels};
  return info;
}

// Opaque above `threshold` of the normalised value, transparent below.
farm::TransferTable stepTable(float threshold) {
  return farm::TransferTable(
      [threshold](float x) { return farm::ColorAlpha{{1, 1, 1}, x > threshold ? 0.5f : 0.0f}; }, 1);
}

}  // namespace

TEST(SplitOptions, ViewAlignedCutsRunAlongTheView) {
  std::mt19937 rng(4);
  const Vec3i g{16, 16, 16};
  const std::vector<float> w(size_t(g.volume()), 1.0f);
  // Eyes far out along each axis: the cut planes contain the view direction.
  for (int axis = 0; axis < 3; ++axis) {
    SplitOptions o;
    o.alignToView = true;
    o.eye = toFloat(g) * 0.5f;
    o.eye[axis] += 200;
    for (int p : {2, 3, 4, 7}) {
      const Decomposition d = Decomposition::build(g, w, p, o);
      expectTiling(d);
      expectVisibilityOrder(d, o.eye, rng);
      for (const Decomposition::Node& n : d.nodes())
        if (n.leaf < 0) {
          EXPECT_NE(n.axis, axis) << "P = " << p;
        }
    }
  }
}

TEST(SplitOptions, FreePartsKeepTheTopOfTheReference) {
  std::mt19937 rng(5);
  const Vec3i g{16, 12, 8};
  const std::vector<float> w = sphereWeights(g, rng);
  const Decomposition ref = Decomposition::build(g, w, 8);
  SplitOptions o;
  o.alignToView = true;
  o.eye = {8, -300, 4};
  o.reference = &ref;
  for (int free : {1, 2, 4, 8}) {
    o.freeParts = free;
    const Decomposition d = Decomposition::build(g, w, 8, o);
    expectTiling(d);
    for (size_t i = 0; i < d.nodes().size(); ++i) {
      const Decomposition::Node &n = d.nodes()[i], &r = ref.nodes()[i];
      ASSERT_EQ(n.parts, r.parts);
      if (n.parts > free) {
        EXPECT_EQ(n.axis, r.axis);
        EXPECT_EQ(n.plane, r.plane);
      }
    }
    // Every leaf lies in the box its rank holds: the reference node of at most `free` parts.
    for (int leaf = 0; leaf < 8; ++leaf) {
      const Bounds3i held = ref.ancestorWithin(leaf, free).box, box = d.box(leaf);
      EXPECT_GE(ref.ancestorWithin(leaf, free).parts, 1);
      if (!box.empty()) {
        EXPECT_EQ(box.intersect(held), box) << "leaf " << leaf << " free " << free;
      }
    }
    if (free == 1) {
      for (int leaf = 0; leaf < 8; ++leaf) EXPECT_EQ(d.box(leaf), ref.box(leaf));
    }
  }
  EXPECT_EQ(ref.ancestorWithin(3, 8).parts, 8);  // the root
  EXPECT_EQ(ref.ancestorWithin(3, 1).leaf, 3);
  EXPECT_EQ(ref.ancestorWithin(5, 2).parts, 2);
}

TEST(ViewBalancer, NearerBricksAndVisibleBricksWeighMore) {
  const farm::VolumeInfo info = cubeInfo(128);  // 16^3 bricks
  const Vec3i g = info.brickGrid();
  const std::vector<float> w(size_t(g.volume()), 1.0f);
  const Decomposition ref = Decomposition::build(g, w, 2);
  const farm::TransferTable tf = stepTable(0.5f);
  auto at = [&](int x, int y, int z) { return (size_t(z) * g.y + y) * g.x + x; };
  // Seen from +x: the cut runs along the view (y or z), through the middle.
  const farm::Camera fromX({0, 90, 1}, info.worldBounds(), 64, 64);
  ViewBalancer vb(info, w, ref, 2);
  const Decomposition& d = vb.plan(fromX, tf);
  EXPECT_NE(d.nodes()[0].axis, 0);
  EXPECT_EQ(d.nodes()[0].plane, 8);
  // A brick near the eye covers more of the screen than one far from it.
  const std::vector<float>& c = vb.brickCosts();
  EXPECT_GT(c[at(15, 8, 8)], 1.5f * c[at(0, 8, 8)]);
  EXPECT_NEAR(c[at(8, 8, 8)], 1.0f, 0.1f) << "about 1 at the eye's distance to the centre";

  // Values rise with z: only the upper half is visible under the transfer function.
  auto ranges = std::make_shared<BrickRanges>();
  for (int z = 0; z < g.z; ++z)
    for (int y = 0; y < g.y; ++y)
      for (int x = 0; x < g.x; ++x) {
        ranges->lo.push_back(z < 8 ? 0.0f : 0.9f);
        ranges->hi.push_back(z < 8 ? 0.1f : 1.0f);
      }
  ViewBalancer visible(info, w, ref, 2);
  visible.setBrickRanges(ranges);
  const Decomposition& v = visible.plan(fromX, tf);
  const std::vector<float>& cv = visible.brickCosts();
  EXPECT_NEAR(cv[at(8, 8, 4)] / cv[at(8, 8, 11)], ViewBalancer::kSkippedBrickCost, 0.01f);
  // The estimated work is shared evenly, whichever axis the cut took.
  const std::vector<double> cost = visible.estimatedBoxCosts();
  EXPECT_NEAR(cost[0] / (cost[0] + cost[1]), 0.5, 0.05);
  EXPECT_NE(v.nodes()[0].axis, 0);
}

TEST(ViewBalancer, LearnsFromMeasuredBoxTimes) {
  const farm::VolumeInfo info = cubeInfo(128);
  const Vec3i g = info.brickGrid();
  const std::vector<float> w(size_t(g.volume()), 1.0f);
  const Decomposition ref = Decomposition::build(g, w, 2);
  const farm::TransferTable tf = stepTable(0.0f);
  const farm::Camera cam({90, 90, 1}, info.worldBounds(), 64, 64);
  ViewBalancer vb(info, w, ref, 2);
  const Decomposition first = vb.plan(cam, tf);
  // Box 0 took three times as long as box 1 (say, its rank shares a busy core).
  for (int frame = 0; frame < 6; ++frame) {
    const Decomposition& d = vb.plan(cam, tf);
    const double v0 = double(d.box(0).volume()), v1 = double(d.box(1).volume());
    vb.learn({3.0 * v0, 1.0 * v1});
  }
  const Decomposition& later = vb.plan(cam, tf);
  EXPECT_EQ(later.nodes()[0].axis, first.nodes()[0].axis);
  EXPECT_LT(later.box(0).volume(), first.box(0).volume()) << "the slow box shrinks";
  const double share = double(later.box(0).volume()) / double(later.box(0).volume() + later.box(1).volume());
  EXPECT_NEAR(share, 0.25, 0.07) << "a box three times as costly per brick gets a quarter";
  // Times that agree with the estimates change nothing.
  ViewBalancer calm(info, w, ref, 2);
  const Decomposition a = calm.plan(cam, tf);
  const std::vector<double> est = calm.estimatedBoxCosts();
  calm.learn(est);
  EXPECT_EQ(calm.plan(cam, tf).box(0), a.box(0));
  EXPECT_THROW(calm.learn({1.0}), std::invalid_argument);
}
