#include "worker/decomposition/view_balancer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace worker {

namespace {

size_t brickIndex(Vec3i grid, int x, int y, int z) { return (size_t(z) * grid.y + y) * grid.x + x; }

// How far one frame's measurement moves a box's density: half of the way (as
// an exponent) and at most 4x, so that a frame on a momentarily busy core
// does not swing the next split all the way. On the orbit of
// bench_balance_work (learning from samples) rates of 0.25 to 1 balance alike.
constexpr double kLearningRate = 0.5;
constexpr double kMaxCorrection = 4.0;

}  // namespace

BrickRanges brickRangesOf(const farm::BrickVolume& volume) {
  const Vec3i g = volume.brickGrid();
  const float bg = volume.info().background;
  const Bounds3i& loaded = volume.loaded();
  const Vec3i dims = volume.info().dims;
  BrickRanges r;
  r.lo.assign(size_t(g.volume()), std::numeric_limits<float>::infinity());
  r.hi.assign(size_t(g.volume()), -std::numeric_limits<float>::infinity());
  for (int z = 0; z < g.z; ++z)
    for (int y = 0; y < g.y; ++y)
      for (int x = 0; x < g.x; ++x) {
        const Vec3i b{x, y, z};
        bool whole = true;
        for (int a = 0; a < 3; ++a)
          whole = whole && loaded.lo[a] <= b[a] * farm::kBrickSize &&
                  std::min(b[a] * farm::kBrickSize + farm::kPaddedSize, dims[a]) <= loaded.hi[a];
        if (!whole) continue;
        const int32_t id = volume.brickId(b);
        const size_t i = brickIndex(g, x, y, z);
        r.lo[i] = id < 0 ? bg : volume.brickMin(id);
        r.hi[i] = id < 0 ? bg : volume.brickMax(id);
      }
  return r;
}

ViewBalancer::ViewBalancer(const farm::VolumeInfo& info, const std::vector<float>& brickWeights,
                           const Decomposition& reference, int freeParts)
    : info_(info), reference_(reference), freeParts_(freeParts), density_(brickWeights), last_(reference) {
  if (density_.size() != size_t(info.brickGrid().volume()))
    throw std::invalid_argument("ViewBalancer: one weight per brick expected");
  // A floor under every brick: even an empty one costs the rays that cross it,
  // and a density of zero could never learn otherwise.
  const double mean =
      std::accumulate(density_.begin(), density_.end(), 0.0) / double(std::max<size_t>(density_.size(), 1));
  const float floor = float(std::max(mean, 1e-30) * 1e-3);
  for (float& d : density_) d = std::max(d, floor);
}

const Decomposition& ViewBalancer::plan(const farm::Camera& camera, const std::vector<const farm::TransferTable*>& tables) {
  const Vec3i g = info_.brickGrid();
  const Vec3f eye = camera.eye();
  const float d0sq = std::max(dot(eye, eye), 1e-12f);  // the volume's centre is the world origin
  const Vec3f half = toFloat(info_.dims - Vec3i{1, 1, 1}) * 0.5f;
  const bool ranged = ranges_ && ranges_->lo.size() == density_.size() && ranges_->hi.size() == density_.size();
  costs_.resize(density_.size());
  for (int z = 0; z < g.z; ++z)
    for (int y = 0; y < g.y; ++y)
      for (int x = 0; x < g.x; ++x) {
        const size_t i = brickIndex(g, x, y, z);
        const Vec3f index = Vec3f{float(x) + 0.5f, float(y) + 0.5f, float(z) + 0.5f} * float(farm::kBrickSize);
        const Vec3f world = (index - half) * info_.spacing;
        const Vec3f d = world - eye;
        float cost = density_[i] * d0sq / std::max(dot(d, d), 1e-12f);
        if (ranged && ranges_->lo[i] <= ranges_->hi[i] &&
            std::all_of(tables.begin(), tables.end(), [&](const farm::TransferTable* tf) {
              return tf->transparentOver(info_.normalise(ranges_->lo[i]), info_.normalise(ranges_->hi[i]));
            }))
          cost *= kSkippedBrickCost;
        costs_[i] = cost;
      }
  SplitOptions options;
  options.reference = &reference_;
  options.freeParts = freeParts_;
  options.leafBlocks = reference_.leafBlocks();  // the same tree shape: nodes stay subtrees
  options.alignToView = true;
  options.eye = worldToBrickCoords(eye, info_);
  options.brickSize = info_.spacing * float(farm::kBrickSize);
  last_ = Decomposition::build(g, costs_, reference_.parts(), options);
  return last_;
}

std::vector<double> ViewBalancer::estimatedBoxCosts() const {
  std::vector<double> sums(last_.boxes().size(), 0.0);
  if (costs_.empty()) return sums;
  const Vec3i g = info_.brickGrid();
  for (size_t leaf = 0; leaf < sums.size(); ++leaf) {
    const Bounds3i& b = last_.box(int(leaf));
    for (int z = b.lo.z; z < b.hi.z; ++z)
      for (int y = b.lo.y; y < b.hi.y; ++y)
        for (int x = b.lo.x; x < b.hi.x; ++x) sums[leaf] += costs_[brickIndex(g, x, y, z)];
  }
  return sums;
}

void ViewBalancer::learn(const std::vector<double>& boxSeconds) {
  if (boxSeconds.size() != last_.boxes().size()) throw std::invalid_argument("ViewBalancer::learn: one time per box");
  const std::vector<double> estimated = estimatedBoxCosts();
  double measuredSum = 0, estimatedSum = 0;
  for (size_t i = 0; i < estimated.size(); ++i) {
    if (!(boxSeconds[i] > 0) || !(estimated[i] > 0)) continue;
    measuredSum += boxSeconds[i];
    estimatedSum += estimated[i];
  }
  if (!(measuredSum > 0) || !(estimatedSum > 0)) return;
  // Seconds per unit of estimate over the whole frame: a box that took more
  // than its share gets denser, one that took less lighter; the mean stays.
  const double rate = measuredSum / estimatedSum;
  const Vec3i g = info_.brickGrid();
  for (size_t leaf = 0; leaf < estimated.size(); ++leaf) {
    if (!(boxSeconds[leaf] > 0) || !(estimated[leaf] > 0)) continue;
    const double correction = std::clamp(std::pow(boxSeconds[leaf] / (estimated[leaf] * rate), kLearningRate),
                                         1.0 / kMaxCorrection, kMaxCorrection);
    const Bounds3i& b = last_.box(int(leaf));
    for (int z = b.lo.z; z < b.hi.z; ++z)
      for (int y = b.lo.y; y < b.hi.y; ++y)
        for (int x = b.lo.x; x < b.hi.x; ++x) {
          float& d = density_[brickIndex(g, x, y, z)];
          d = float(d * correction);
        }
  }
  // Keep the scale near 1 so that repeated corrections never under- or overflow.
  const double mean = std::accumulate(density_.begin(), density_.end(), 0.0) / double(density_.size());
  if (mean > 0 && std::isfinite(mean))
    for (float& d : density_) d = float(d / mean);
}

}  // namespace worker
