#include "worker/groups/frame_renderer.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "farm/animation/time_sample.h"
#include "farm/render/frame_setup.h"

namespace worker {

FrameRenderer::FrameRenderer(MPI_Comm group, const farm::JobSpec& job, std::shared_ptr<const farm::VolumeSource> source)
    : group_(group), job_(job), source_(std::move(source)), settings_(farm::RenderSettings::fromJob(job)) {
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
  for (auto it = cache_.begin(); it != cache_.end(); ++it)
    if (it->first == index) {
      cache_.splice(cache_.begin(), cache_, it);
      return cache_.front().second;
    }
  const auto start = std::chrono::steady_clock::now();
  auto v = source_->load(index, loadRegion_);
  ++loads_;
  stats_.loadSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  spdlog::debug("loaded time step {} ({} bricks, {:.1f} MB)", index, v->storedBricks(), v->memoryBytes() / 1e6);
  cache_.emplace_front(index, v);
  // Two steps cover a blend; frames move forward in time, so older steps go.
  while (cache_.size() > 2) cache_.pop_back();
  return v;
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
