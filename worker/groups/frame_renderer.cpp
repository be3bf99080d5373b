#include "worker/groups/frame_renderer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "farm/animation/time_sample.h"
#include "farm/render/frame_setup.h"
#include "worker/groups/render_groups.h"

namespace worker {

namespace {

// Bytes a rank needs per voxel it holds: float32 in padded bricks (9^3 / 8^3)
// and the ghost layer, for the two time steps the cache keeps.
constexpr double kHeldBytesPerVoxel = 4.0 * 1.5 * 2;

// The ranks' view of one frame, exchanged before compositing.
struct RankFrame {
  double renderSeconds;
  uint64_t splitHash;  // every rank must have split the volume alike
};

uint64_t hashOf(const Decomposition& d) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a over the planes
  for (const Decomposition::Node& n : d.nodes())
    for (int v : {n.axis, n.plane}) {
      h ^= uint64_t(uint32_t(v));
      h *= 1099511628211ull;
    }
  return h;
}

// The largest node size whose ranks can each hold their node's box within
// `budget` (1 when none above a single box fits): the same on every rank.
int chooseFreeParts(const Decomposition& split, const farm::VolumeInfo& info, int ghost, uint64_t budget,
                    int stepsPerFrame) {
  for (int parts = split.parts(); parts > 1; --parts) {
    double largest = 0;
    int nodeParts = 1;  // the largest node of at most `parts` ranks
    for (int leaf = 0; leaf < split.parts(); ++leaf) {
      const Decomposition::Node& node = split.ancestorWithin(leaf, parts);
      const Bounds3i held = voxelRegion(node.box, info, ghost);
      largest = std::max(largest, double(held.volume()) * kHeldBytesPerVoxel * stepsPerFrame);
      nodeParts = std::max(nodeParts, node.parts);
    }
    if (largest <= double(budget)) return nodeParts;
  }
  return 1;
}

}  // namespace

FrameRenderer::FrameRenderer(MPI_Comm group, const farm::JobSpec& job, std::shared_ptr<const farm::VolumeSource> source,
                             uint64_t memoryBudgetPerRank)
    : group_(group), job_(job), source_(std::move(source)), settings_(farm::RenderSettings::fromJob(job)) {
  MPI_Comm_rank(group_, &rank_);
  MPI_Comm_size(group_, &size_);
  const farm::VolumeInfo& info = source_->info();
  // Every rank computes the same split from the same weights: no communication.
  const std::vector<float> weights = source_->brickWeights();
  decomposition_ = Decomposition::build(info.brickGrid(), weights, size_);
  const int ghost = farm::ghostVoxels(settings_);
  if (size_ > 1 && job.balance == "view") {
    const uint64_t budget = memoryBudgetPerRank > 0 ? memoryBudgetPerRank : defaultMemoryBudgetPerRank(group_);
    freeParts_ = chooseFreeParts(decomposition_, info, ghost, budget, job.effects.timeBlend ? 2 : 1);
    if (freeParts_ > 1) balancer_ = std::make_unique<ViewBalancer>(info, weights, decomposition_, freeParts_);
  }
  const Bounds3i held = decomposition_.ancestorWithin(rank_, freeParts_).box;
  loadRegion_ = size_ == 1 || freeParts_ >= size_ ? info.voxelBounds() : voxelRegion(held, info, ghost);
  composite_.strategy = job.compositing;
  composite_.radixK = job.radixK;
  composite_.float16 = job.float16Wire;
  if (!findCompositeStrategy(composite_.strategy))
    throw std::invalid_argument("unknown compositing strategy '" + composite_.strategy + "' (known: " +
                                compositeStrategyNames() + ")");
  if (size_ > 1)
    spdlog::debug("group rank {}/{}: bricks {}, voxels {}, boxes {} per view below nodes of {} ranks", rank_, size_,
                  decomposition_.box(rank_).toString(), loadRegion_.toString(), balancer_ ? "split" : "fixed",
                  freeParts_);
}

const FrameRenderer::Step& FrameRenderer::cachedStep(int index) {
  for (auto it = cache_.begin(); it != cache_.end(); ++it)
    if (it->index == index) {
      cache_.splice(cache_.begin(), cache_, it);
      return cache_.front();
    }
  const auto start = std::chrono::steady_clock::now();
  Step s{index, source_->load(index, loadRegion_), nullptr};
  ++loads_;
  stats_.loadSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  spdlog::debug("loaded time step {} ({} bricks, {:.1f} MB)", index, s.volume->storedBricks(),
                s.volume->memoryBytes() / 1e6);
  if (balancer_) {
    // Every rank knows the bricks it holds; together they know all of them.
    BrickRanges r = brickRangesOf(*s.volume);
    MPI_Allreduce(MPI_IN_PLACE, r.lo.data(), int(r.lo.size()), MPI_FLOAT, MPI_MIN, group_);
    MPI_Allreduce(MPI_IN_PLACE, r.hi.data(), int(r.hi.size()), MPI_FLOAT, MPI_MAX, group_);
    s.ranges = std::make_shared<const BrickRanges>(std::move(r));
  }
  cache_.push_front(std::move(s));
  // Two steps cover a blend; frames move forward in time, so older steps go.
  while (cache_.size() > 2) cache_.pop_back();
  return cache_.front();
}

farm::PartialImage FrameRenderer::render(const FrameRequest& req) {
  const farm::VolumeInfo& info = source_->info();
  const farm::TimeSample ts = farm::sampleTime(req.time, source_->timesteps(), job_.effects.timeBlend);
  farm::FrameVolume fv;
  const Step a = cachedStep(ts.step0);  // copies of the handles: the next lookup may evict
  Step b{-1, nullptr, nullptr};
  fv.a = a.volume.get();
  if (ts.step1 != ts.step0) {
    b = cachedStep(ts.step1);
    fv.b = b.volume.get();
    fv.blend = ts.weight;
  }
  const farm::TransferTable tf =
      req.curve >= 0 ? farm::makeCurveTable(job_, req.curve) : farm::makeTransferTable(job_, req.ranges);
  const farm::Camera cam = farm::makeCamera(req.view, info, req.width, req.height);
  if (req.halfOpacityDepth && size_ > 1)
    throw std::invalid_argument("half-opacity depth needs render groups of one rank (a box cannot know the opacity in front of it)");
  if (balancer_) {
    std::shared_ptr<const BrickRanges> ranges = a.ranges;
    if (b.ranges) {  // a blend of two steps can take values of either
      auto both = std::make_shared<BrickRanges>(*a.ranges);
      for (size_t i = 0; i < both->lo.size(); ++i) {
        both->lo[i] = std::min(both->lo[i], b.ranges->lo[i]);
        both->hi[i] = std::max(both->hi[i], b.ranges->hi[i]);
      }
      ranges = both;
    }
    balancer_->setBrickRanges(ranges);
    split_ = &balancer_->plan(cam, tf);
  }
  std::vector<float> rectDepth;
  const double renderedBefore = stats_.renderSeconds;
  farm::PartialImage local = farm::renderPartial(fv, cam, tf, settings_, split_->box(rank_), stats_,
                                                 req.halfOpacityDepth ? &rectDepth : nullptr);
  if (size_ == 1) {
    if (req.halfOpacityDepth) {
      // From the image's rect to the whole frame.
      depth_.assign(size_t(req.width) * req.height, -1.0f);
      const farm::Rect2i r = local.rect();
      for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; ++x)
          depth_[size_t(y) * req.width + x] = rectDepth[size_t(y - r.y0) * r.width() + (x - r.x0)];
    }
    return local.cropped({0, 0, req.width, req.height});
  }
  // Every rank's render time: the imbalance of this frame, and what the
  // balancer learns for the next. Waiting here is waiting for the slowest.
  const RankFrame mine{stats_.renderSeconds - renderedBefore, hashOf(*split_)};
  std::vector<RankFrame> all(static_cast<size_t>(size_));
  const auto waitStart = std::chrono::steady_clock::now();
  MPI_Allgather(&mine, sizeof mine, MPI_BYTE, all.data(), sizeof mine, MPI_BYTE, group_);
  stats_.balanceWaitSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - waitStart).count();
  std::vector<double> seconds;
  for (const RankFrame& f : all) {
    if (f.splitHash != mine.splitHash)
      throw std::runtime_error("the ranks of a render group split the volume differently (rank " +
                               std::to_string(rank_) + ")");
    seconds.push_back(f.renderSeconds);
  }
  const double slowest = *std::max_element(seconds.begin(), seconds.end());
  double mean = 0;
  for (double s : seconds) mean += s / double(seconds.size());
  const double imbalance = mean > 0 ? slowest / mean : 1.0;
  ++stats_.groupFrames;
  stats_.imbalanceSum += imbalance;
  stats_.imbalanceMax = std::max(stats_.imbalanceMax, imbalance);
  if (balancer_) balancer_->learn(seconds);

  // Sort-last: the k-d tree orders the boxes for this eye; rank numbers play no part.
  const std::vector<int> order = split_->visibilityOrder(worldToBrickCoords(cam.eye(), info));
  CompositeStats cs;
  farm::PartialImage frame = composite(group_, local, order, composite_, &cs);
  stats_.compositeSeconds += cs.seconds;
  spdlog::debug("frame: render {:.1f} ms (imbalance {:.3f}), composite {:.1f} ms (pack {:.1f}, wait {:.1f}, "
                "over {:.1f}), {} bytes out", 1e3 * mine.renderSeconds, imbalance, 1e3 * cs.seconds, 1e3 * cs.packSeconds,
                1e3 * cs.waitSeconds, 1e3 * cs.compositeSeconds, cs.bytesSent);
  return frame;
}

}  // namespace worker
