#include "worker/groups/frame_renderer.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "farm/animation/time_sample.h"
#include "farm/render/frame_setup.h"

namespace worker {

FrameRenderer::FrameRenderer(MPI_Comm group, const farm::JobSpec& job, std::shared_ptr<const farm::VolumeSource> source)
    : group_(group),
      job_(job),
      source_(std::move(source)),
      settings_(farm::RenderSettings::fromJob(job)),
      cache_([src = source_](int step, const farm::Bounds3i& region) { return src->load(step, region); }, 2) {
  MPI_Comm_rank(group_, &rank_);
  MPI_Comm_size(group_, &size_);
  const farm::VolumeInfo& info = source_->info();
  // Every rank computes the same split from the same weights: no communication.
  decomposition_ = Decomposition::build(info.brickGrid(), source_->brickWeights(), size_);
  ownedBricks_ = decomposition_.box(rank_);
  loadRegion_ = size_ == 1 ? info.voxelBounds() : voxelRegion(ownedBricks_, info, farm::ghostVoxels(settings_));
  composite_.strategy = job.compositing;
  composite_.radixK = job.radixK;
  composite_.float16 = job.float16Wire;
  if (!findCompositeStrategy(composite_.strategy))
    throw std::invalid_argument("unknown compositing strategy '" + composite_.strategy + "' (known: " +
                                compositeStrategyNames() + ")");
  if (size_ > 1)
    spdlog::debug("group rank {}/{}: bricks {}, voxels {}", rank_, size_, ownedBricks_.toString(), loadRegion_.toString());
}

std::shared_ptr<const farm::BrickVolume> FrameRenderer::step(int index) {
  const uint64_t before = cache_.stats().loads;
  auto v = cache_.get(index, loadRegion_);
  if (cache_.stats().loads != before)
    spdlog::debug("loaded time step {} ({} bricks, {:.1f} MB)", index, v->storedBricks(), v->memoryBytes() / 1e6);
  syncLoadStats();
  return v;
}

void FrameRenderer::enablePrefetch(uint64_t memoryBudgetBytes) {
  prefetch_ = true;
  prefetchBudget_ = memoryBudgetBytes;
}

void FrameRenderer::prefetchAfter(const farm::TimeSample& ts, float time) {
  if (!prefetch_) return;
  if (!std::isnan(lastTime_) && time != lastTime_) direction_ = time > lastTime_ ? 1 : -1;
  lastTime_ = time;
  const int next = direction_ > 0 ? std::max(ts.step0, ts.step1) + 1 : std::min(ts.step0, ts.step1) - 1;
  if (next < 0 || next >= source_->timesteps()) return;
  const uint64_t held = ts.step1 != ts.step0 ? 2 : 1;
  if ((held + 1) * cache_.largestStepBytes() > prefetchBudget_) return;  // memory first
  cache_.prefetch(next, loadRegion_, {ts.step0, ts.step1});
}

void FrameRenderer::syncLoadStats() {
  const StepLoadStats& c = cache_.stats();
  stats_.loadSeconds = c.loadSeconds;
  stats_.stepsLoaded = c.loads;
  stats_.stepsPrefetched = c.prefetched;
  stats_.prefetchesUnused = c.prefetchUnused;
  stats_.loadHiddenSeconds = c.hiddenSeconds;
}

farm::PartialImage FrameRenderer::render(const FrameRequest& req) {
  const farm::VolumeInfo& info = source_->info();
  const farm::TimeSample ts = farm::sampleTime(req.time, source_->timesteps(), job_.effects.timeBlend);
  farm::FrameVolume fv;
  auto a = step(ts.step0);
  std::shared_ptr<const farm::BrickVolume> b;
  fv.a = a.get();
  if (ts.step1 != ts.step0) {
    b = step(ts.step1);
    fv.b = b.get();
    fv.blend = ts.weight;
  }
  prefetchAfter(ts, req.time);  // loads while this frame renders
  const farm::TransferTable tf =
      req.curve >= 0 ? farm::makeCurveTable(job_, req.curve) : farm::makeTransferTable(job_, req.ranges);
  const farm::Camera cam = farm::makeCamera(req.view, info, req.width, req.height);
  if (req.halfOpacityDepth && size_ > 1)
    throw std::invalid_argument("half-opacity depth needs render groups of one rank (a box cannot know the opacity in front of it)");
  std::vector<float> rectDepth;
  farm::PartialImage local =
      farm::renderPartial(fv, cam, tf, settings_, ownedBricks_, stats_, req.halfOpacityDepth ? &rectDepth : nullptr);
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
  // Sort-last: the k-d tree orders the boxes for this eye; rank numbers play no part.
  const std::vector<int> order = decomposition_.visibilityOrder(worldToBrickCoords(cam.eye(), info));
  CompositeStats cs;
  farm::PartialImage frame = composite(group_, local, order, composite_, &cs);
  stats_.compositeSeconds += cs.seconds;
  return frame;
}

}  // namespace worker
