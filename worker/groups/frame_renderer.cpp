#include "worker/groups/frame_renderer.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "farm/animation/time_sample.h"
#include "farm/isosurface/isosurface.h"
#include "farm/render/frame_setup.h"

namespace worker {

namespace {
// A renderer's cell for surface hits in world space: its bricks, reaching to
// infinity where they touch the domain's faces (raycaster.cpp does the same in
// index space), for culling what its Embree scene builds.
farm::Bounds3f surfaceCellWorld(const farm::Bounds3i& bricks, const farm::VolumeInfo& info) {
  constexpr float kFar = 1e30f;
  const farm::Vec3f zero = info.voxelZeroWorld();
  farm::Bounds3f w;
  for (int a = 0; a < 3; ++a) {
    w.lo[a] = bricks.lo[a] <= 0 ? -kFar : zero[a] + float(bricks.lo[a] * farm::kBrickSize) * info.spacing[a];
    w.hi[a] = bricks.hi[a] >= info.brickGrid()[a] ? kFar : zero[a] + float(bricks.hi[a] * farm::kBrickSize) * info.spacing[a];
  }
  return w;
}
}  // namespace

FrameRenderer::FrameRenderer(MPI_Comm group, const farm::JobSpec& job, std::shared_ptr<const farm::VolumeSource> source)
    : group_(group), job_(job), source_(std::move(source)), settings_(farm::RenderSettings::fromJob(job)) {
  MPI_Comm_rank(group_, &rank_);
  MPI_Comm_size(group_, &size_);
  const farm::VolumeInfo& info = source_->info();
  // Every rank computes the same split from the same weights: no communication.
  decomposition_ = Decomposition::build(info.brickGrid(), source_->brickWeights(), size_);
  ownedBricks_ = decomposition_.box(rank_);
  // Isosurfaces are extracted from the loaded region: they need a wider ghost layer.
  const int ghost = std::max(farm::ghostVoxels(settings_), job.scene.isosurfaces.empty() ? 0 : farm::kIsosurfaceGhostVoxels);
  loadRegion_ = size_ == 1 ? info.voxelBounds() : voxelRegion(ownedBricks_, info, ghost);
  // Scene effects, only what the job declares (docs/effects.md).
  if (job.scene.hasClipping()) clip_ = farm::ClipRegion::fromScene(job.scene, info);
  if (job.scene.hasSurfaces()) {
    std::optional<farm::Bounds3f> cull;
    if (size_ > 1) cull = surfaceCellWorld(ownedBricks_, info);
    surfaces_ = std::make_unique<farm::SceneSurfaces>(job.scene, info, cull);
  }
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

FrameRenderer::LoadedFrame FrameRenderer::loadFrame(float time) {
  const farm::TimeSample ts = farm::sampleTime(time, source_->timesteps(), job_.effects.timeBlend);
  LoadedFrame f;
  f.hold[0] = step(ts.step0);
  f.volume.a = f.hold[0].get();
  f.nearestStep = ts.step0;
  f.nearestVolume = f.volume.a;
  if (ts.step1 != ts.step0) {
    f.hold[1] = step(ts.step1);
    f.volume.b = f.hold[1].get();
    f.volume.blend = ts.weight;
    if (ts.weight >= 0.5f) f.nearestStep = ts.step1, f.nearestVolume = f.volume.b;
  }
  return f;
}

const farm::TransferTable& FrameRenderer::tableFor(const std::vector<farm::RangeSpec>& ranges) {
  const auto same = [](const farm::RangeSpec& a, const farm::RangeSpec& b) {
    return a.index == b.index && a.alpha == b.alpha && a.color.r == b.color.r && a.color.g == b.color.g &&
           a.color.b == b.color.b;
  };
  if (!table_ || ranges.size() != tableRanges_.size() ||
      !std::equal(ranges.begin(), ranges.end(), tableRanges_.begin(), same)) {
    table_ = std::make_unique<farm::TransferTable>(farm::makeTransferTable(job_, ranges));
    tableRanges_ = ranges;
  }
  return *table_;
}

const std::vector<farm::TransferTable>& FrameRenderer::curveTables() {
  if (curves_.empty())
    for (int c = 0; c < job_.transfer.curves; ++c) curves_.push_back(farm::makeCurveTable(job_, c));
  return curves_;
}

const farm::LightVolume& FrameRenderer::lightVolume(int step, const farm::TransferTable& tf) {
  // tableFor keeps one table while the ranges hold: its address names the transfer function.
  if (light_ && lightStep_ == step && lightTable_ == &tf) return *light_;
  const auto start = std::chrono::steady_clock::now();
  std::shared_ptr<const farm::CoarseVolume> coarse;
  for (const auto& [s, c] : coarse_)
    if (s == step) coarse = c;
  if (!coarse) {
    const farm::VolumeInfo& info = source_->info();
    coarse = std::make_shared<const farm::CoarseVolume>(
        farm::coarseVolumeOf(*source_, step, farm::coarseFactorFor(info, job_.scene.shadows->step)));
    coarse_.emplace_front(step, coarse);
    while (coarse_.size() > 2) coarse_.pop_back();
  }
  light_ = std::make_unique<farm::LightVolume>(*coarse, source_->info(), tf,
                                               farm::directionalLightOf(job_.scene.light).towards);
  lightStep_ = step;
  lightTable_ = &tf;
  stats_.loadSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return *light_;
}

farm::PartialImage FrameRenderer::compositeInGroup(const farm::PartialImage& local, const farm::Camera& cam) {
  if (size_ == 1) return local.cropped({0, 0, cam.width(), cam.height()});
  // Sort-last: the k-d tree orders the boxes for this eye; rank numbers play no part.
  const std::vector<int> order = decomposition_.visibilityOrder(worldToBrickCoords(cam.eye(), source_->info()));
  CompositeStats cs;
  farm::PartialImage frame = composite(group_, local, order, composite_, &cs);
  stats_.compositeSeconds += cs.seconds;
  return frame;
}

farm::PartialImage FrameRenderer::render(const FrameRequest& req) {
  if (req.curve >= 0) return mapsOf(req, {curveTables().at(size_t(req.curve))}).front();
  const LoadedFrame frame = loadFrame(req.time);
  const farm::Camera cam = farm::makeCamera(req.view, source_->info(), req.width, req.height);
  farm::FrameEffects fx;
  fx.light = job_.scene.light;
  if (!clip_.empty()) fx.clip = &clip_;
  std::shared_ptr<const farm::SurfaceScene> scene;
  if (surfaces_) {
    scene = surfaces_->forStep(frame.nearestStep, *frame.nearestVolume);  // a blended frame: its nearer step's
    fx.surfaces = scene.get();
  }
  const farm::TransferTable& tf = tableFor(req.ranges);
  if (job_.scene.shadows) fx.shadows = &lightVolume(frame.nearestStep, tf);
  const farm::PartialImage local = farm::renderPartial(frame.volume, cam, tf, settings_, ownedBricks_, stats_, fx);
  return compositeInGroup(local, cam);
}

std::vector<farm::PartialImage> FrameRenderer::renderMaps(const FrameRequest& req) { return mapsOf(req, curveTables()); }

std::vector<farm::PartialImage> FrameRenderer::mapsOf(const FrameRequest& req, const std::vector<farm::TransferTable>& maps) {
  if (req.halfOpacityDepth && size_ > 1)
    throw std::invalid_argument("half-opacity depth needs render groups of one rank (a box cannot know the opacity in front of it)");
  const LoadedFrame frame = loadFrame(req.time);
  const farm::Camera cam = farm::makeCamera(req.view, source_->info(), req.width, req.height);
  std::vector<std::vector<float>> rectDepth;
  std::vector<farm::PartialImage> local = farm::renderMaps(frame.volume, cam, maps, settings_, ownedBricks_, stats_,
                                                           req.halfOpacityDepth ? &rectDepth : nullptr,
                                                           clip_.empty() ? nullptr : &clip_);
  if (req.halfOpacityDepth) {
    // From each map's rect to the whole frame.
    depth_.assign(maps.size(), std::vector<float>(size_t(req.width) * req.height, -1.0f));
    const farm::Rect2i r = local.front().rect();
    for (size_t c = 0; c < maps.size(); ++c)
      for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; ++x)
          depth_[c][size_t(y) * req.width + x] = rectDepth[c][size_t(y - r.y0) * r.width() + (x - r.x0)];
  }
  std::vector<farm::PartialImage> out;
  for (const farm::PartialImage& m : local) out.push_back(compositeInGroup(m, cam));
  return out;
}

}  // namespace worker
