#include "worker/groups/frame_renderer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "farm/accuracy/estimate_ghost_layer.h"
#include "farm/accuracy/quality_setting.h"
#include "farm/animation/time_sample.h"
#include "farm/core/fnv1a.h"
#include "farm/isosurface/isosurface.h"
#include "farm/render/frame_setup.h"
#include "farm/samples/map_coding.h"
#include "worker/groups/job_groups.h"
#include "worker/groups/memory_model.h"
#include "worker/groups/render_groups.h"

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

// The ranks' view of one frame, exchanged before compositing.
struct RankFrame {
  double renderSeconds;
  uint64_t splitHash;  // every rank must have split the volume alike
};

uint64_t hashOf(const Decomposition& d) {
  farm::Fnv1a64 h;  // over the planes
  for (const Decomposition::Node& n : d.nodes())
    for (const int32_t v : {n.axis, n.plane}) h.add(&v, sizeof v);
  return h.value();
}

// The largest node size whose ranks can each hold their node's box within
// `budget` (1 when none above a single box fits): the same on every rank.
int chooseFreeParts(const Decomposition& split, const farm::VolumeInfo& info, int ghost, uint64_t budget,
                    int steps) {
  for (int parts = split.parts(); parts > 1; --parts) {
    double largest = 0;
    int nodeParts = 1;  // the largest node of at most `parts` ranks
    for (int leaf = 0; leaf < split.parts(); ++leaf) {
      const Decomposition::Node& node = split.ancestorWithin(leaf, parts);
      const Bounds3i held = voxelRegion(node.box, info, ghost);
      largest = std::max(largest, double(heldVolumeBytes(held, steps)));
      nodeParts = std::max(nodeParts, node.parts);
    }
    if (largest <= double(budget)) return nodeParts;
  }
  return 1;
}

}  // namespace

FrameRenderer::FrameRenderer(MPI_Comm group, const farm::JobSpec& job, std::shared_ptr<const farm::VolumeSource> source,
                             uint64_t budgetPerRank)
    : group_(group),
      job_(job),
      source_(std::move(source)),
      settings_(farm::RenderSettings::fromJob(job)),
      cache_([src = source_](int step, const farm::Bounds3i& region) { return src->load(step, region); }, 1) {
  MPI_Comm_size(group_, &size_);
  setUpCompositing();  // first: across nodes it renumbers the group's ranks node by node
  MPI_Comm_rank(group_, &rank_);
  const farm::VolumeInfo& info = source_->info();
  // Every rank computes the same split from the same weights: no communication.
  // Across nodes, each node's ranks hold a subtree of it: one layer of depth
  // that the node composites first.
  const std::vector<float> weights = source_->brickWeights();
  SplitOptions byNode;
  if (nodes_) byNode.leafBlocks = nodes_->nodeSizes();
  decomposition_ = Decomposition::build(info.brickGrid(), weights, size_, byNode);
  // Isosurfaces are extracted from the loaded region: they need a wider ghost layer.
  const int ghost = std::max({farm::ghostVoxels(settings_), job.scene.isosurfaces.empty() ? 0 : farm::kIsosurfaceGhostVoxels,
                              farm::estimateGhostVoxels(job)});
  const int steps = stepsHeld(job.effects.timeBlend, source_->timesteps());
  const int layers = layersPerStep(job);  // a gradient channel beside the values
  const uint64_t budget = budgetPerRank > 0 ? budgetPerRank : memoryBudgetPerRank(job, group_);  // collective
  if (size_ > 1 && job.balance == farm::Balance::View) {
    freeParts_ = chooseFreeParts(decomposition_, info, ghost, budget, steps * layers);
    if (freeParts_ > 1) balancer_ = std::make_unique<ViewBalancer>(info, weights, decomposition_, freeParts_);
  }
  const Bounds3i held = decomposition_.ancestorWithin(rank_, freeParts_).box;
  loadRegion_ = size_ == 1 || freeParts_ >= size_ ? info.voxelBounds() : voxelRegion(held, info, ghost);
  // The steps of one frame (memory_model.h), and a step more where the
  // budget has room for it: frames that go back a step load nothing.
  const bool spare = source_->timesteps() > steps && heldVolumeBytes(loadRegion_, (steps + 1) * layers) <= budget;
  cache_.setKeep(size_t(spare ? steps + 1 : steps));
  // Scene effects, only what the job declares (docs/effects.md).
  if (job.scene.hasClipping()) clip_ = farm::ClipRegion::fromScene(job.scene, info);
  if (job.scene.hasSurfaces()) {
    // Culled to what any of this rank's boxes can be: with a balancer, every box of its free node.
    std::optional<farm::Bounds3f> cull;
    if (size_ > 1 && freeParts_ < size_) cull = surfaceCellWorld(held, info);
    surfaces_ = std::make_unique<farm::SceneSurfaces>(job.scene, info, cull);
  }
  if (size_ > 1)
    spdlog::debug("group rank {}/{}: bricks {}, voxels {}, boxes {} per view below nodes of {} ranks", rank_, size_,
                  decomposition_.box(rank_).toString(), loadRegion_.toString(), balancer_ ? "split" : "fixed",
                  freeParts_);
}

void FrameRenderer::setUpCompositing() {
  composite_.strategy = job_.compositing;
  composite_.radixK = job_.radixK;
  composite_.float16 = job_.float16Wire;
  using farm::Compositing;
  if (size_ == 1 || (composite_.strategy != Compositing::Auto && composite_.strategy != Compositing::SharedMemory))
    return;
  shared_ = std::make_unique<SharedImages>(group_);  // collective
  if (shared_->usable()) {
    composite_.shared = shared_.get();
    return;
  }
  shared_.reset();  // collective too: every rank got the same answer
  if (composite_.strategy == Compositing::SharedMemory)  // the preflight refuses this before any frame
    throw std::invalid_argument("compositing strategy 'shared-memory' needs every rank of a render group on one node");
  // Across nodes: each node's ranks consecutive (so that a subtree of the
  // split can be theirs), then their layout for two-level compositing.
  nodes_ = std::make_unique<NodeLayout>(group_);
  if (!nodes_->nodesAreBlocks()) {  // rare: mpirun --map-by node, for one
    nodes_.reset();
    group_ = ownGroup_ = NodeLayout::groupedByNode(group_);
    nodes_ = std::make_unique<NodeLayout>(group_);
  }
  composite_.nodes = nodes_.get();
}

FrameRenderer::~FrameRenderer() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (finalized) return;
  nodes_.reset();
  shared_.reset();
  if (ownGroup_ != MPI_COMM_NULL) MPI_Comm_free(&ownGroup_);
}

SharedImages* FrameRenderer::partialsMemory() const { return shared_ ? shared_.get() : nodes_ ? nodes_->shared() : nullptr; }

std::shared_ptr<const farm::BrickVolume> FrameRenderer::step(int index) {
  const uint64_t before = cache_.stats().loads;
  auto v = cache_.get(index, loadRegion_);
  if (cache_.stats().loads != before)
    spdlog::debug("loaded time step {} ({} bricks, {:.1f} MB)", index, v->storedBricks(), v->memoryBytes() / 1e6);
  syncLoadStats();
  return v;
}

FrameRenderer::Step FrameRenderer::cachedStep(int index) {
  Step s{index, step(index), nullptr};
  if (!balancer_) return s;
  for (auto it = ranges_.begin(); it != ranges_.end(); ++it)
    if (it->first == index) {
      ranges_.splice(ranges_.begin(), ranges_, it);
      s.ranges = it->second;
      return s;
    }
  // Every rank knows the bricks it holds; together they know all of them.
  BrickRanges r = brickRangesOf(*s.volume);
  MPI_Allreduce(MPI_IN_PLACE, r.lo.data(), int(r.lo.size()), MPI_FLOAT, MPI_MIN, group_);
  MPI_Allreduce(MPI_IN_PLACE, r.hi.data(), int(r.hi.size()), MPI_FLOAT, MPI_MAX, group_);
  s.ranges = std::make_shared<const BrickRanges>(std::move(r));
  ranges_.emplace_front(index, s.ranges);
  // Two steps cover a blend; frames move forward in time, so older steps go.
  while (ranges_.size() > 2) ranges_.pop_back();
  return s;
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
  if ((held + 1) * cache_.largestStepBytes() > prefetchBudget_) {  // memory first
    if (!prefetchRefused_)
      spdlog::info("prefetch off: {} time steps of {:.1f} MB do not fit the memory budget of {:.1f} MB per rank; "
                   "each step loads when a frame needs it",
                   held + 1, cache_.largestStepBytes() / 1e6, prefetchBudget_ / 1e6);
    prefetchRefused_ = true;
    return;
  }
  cache_.prefetch(next, loadRegion_, {ts.step0, ts.step1});
}

void FrameRenderer::syncLoadStats() {
  const StepLoadStats& c = cache_.stats();
  stats_.loadSeconds = c.loadSeconds + lightLoadSeconds_;
  stats_.stepsLoaded = c.loads;
  stats_.stepsPrefetched = c.prefetched;
  stats_.prefetchesUnused = c.prefetchUnused;
  stats_.loadHiddenSeconds = c.hiddenSeconds;
}

FrameRenderer::LoadedFrame FrameRenderer::loadFrame(float time) {
  const farm::TimeSample ts = farm::sampleTime(time, source_->timesteps(), job_.effects.timeBlend);
  LoadedFrame f;
  f.hold[0] = cachedStep(ts.step0);  // a copy: the next lookup may evict
  f.volume.a = f.hold[0].volume.get();
  f.nearestStep = ts.step0;
  f.nearestVolume = f.volume.a;
  if (ts.step1 != ts.step0) {
    f.hold[1] = cachedStep(ts.step1);
    f.volume.b = f.hold[1].volume.get();
    f.volume.blend = ts.weight;
    if (ts.weight >= 0.5f) f.nearestStep = ts.step1, f.nearestVolume = f.volume.b;
  }
  prefetchAfter(ts, time);  // loads while this frame renders
  return f;
}

namespace {
// Whether tables baked for `a` serve `b` (the step and classification bake into them).
bool bakesAlike(const farm::QualitySpec& a, const farm::QualitySpec& b) {
  return a.step == b.step && a.classification == b.classification;
}
}  // namespace

farm::RenderSettings FrameRenderer::settingsFor(const FrameRequest& req) const {
  farm::RenderSettings s = settings_;
  if (req.quality) {
    farm::JobSpec j = job_;
    j.quality = *req.quality;
    s = farm::RenderSettings::fromJob(j);
  }
  s.only = req.only;
  s.wholeBrickReach = req.wholeBrickReach;
  return s;
}

const farm::TransferTable& FrameRenderer::tableFor(const std::vector<farm::RangeSpec>& ranges,
                                                   const farm::QualitySpec& quality) {
  const auto same = [](const farm::RangeSpec& a, const farm::RangeSpec& b) {
    return a.index == b.index && a.alpha == b.alpha && a.color.r == b.color.r && a.color.g == b.color.g &&
           a.color.b == b.color.b;
  };
  for (auto it = tables_.begin(); it != tables_.end(); ++it)
    if (it->ranges.size() == ranges.size() && bakesAlike(quality, it->quality) &&
        std::equal(ranges.begin(), ranges.end(), it->ranges.begin(), same)) {
      tables_.splice(tables_.begin(), tables_, it);
      return *tables_.front().table;
    }
  farm::JobSpec j = job_;
  j.quality = quality;
  tables_.push_front({ranges, quality, std::make_unique<farm::TransferTable>(farm::makeTransferTable(j, ranges))});
  if (tables_.size() > kBakedTables) tables_.pop_back();
  return *tables_.front().table;
}

const std::vector<farm::TransferTable>& FrameRenderer::curveTables(const farm::QualitySpec& quality) {
  for (auto it = curves_.begin(); it != curves_.end(); ++it)
    if (bakesAlike(quality, it->first)) {
      curves_.splice(curves_.begin(), curves_, it);
      return curves_.front().second;
    }
  farm::JobSpec j = job_;
  j.quality = quality;
  std::vector<farm::TransferTable> maps;
  for (int c = 0; c < job_.transfer.curves; ++c) maps.push_back(farm::makeCurveTable(j, c, farm::kMapPeakOpacity));
  curves_.emplace_front(quality, std::move(maps));
  if (curves_.size() > kBakedTables) curves_.pop_back();
  return curves_.front().second;
}

const farm::LightVolume& FrameRenderer::lightVolume(int step, const std::vector<farm::RangeSpec>& ranges,
                                                   const farm::TransferTable& tf) {
  // The sweep reads only the per-voxel opacity of the ranges (TransferTable::voxelAlphaAt),
  // which neither the step nor the classification changes: the accuracy pilot's
  // and checks' renders at other settings share the frame's light volume.
  const auto sameOpacity = [](const farm::RangeSpec& a, const farm::RangeSpec& b) {
    return a.index == b.index && a.alpha == b.alpha;
  };
  if (light_ && lightStep_ == step && lightRanges_.size() == ranges.size() &&
      std::equal(ranges.begin(), ranges.end(), lightRanges_.begin(), sameOpacity))
    return *light_;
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
  lightRanges_ = ranges;
  ++lightBuilds_;
  lightLoadSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  syncLoadStats();
  return *light_;
}

namespace {
// Which entries a table makes transparent, as the balancer asks it
// (TransferTable::transparentOver of a brick's value range): per pair of
// entries (i, i + 1), which every range's answer is made of.
std::vector<bool> transparencyOf(const farm::TransferTable& tf) {
  constexpr int n = farm::TransferTable::kEntries;
  std::vector<bool> t(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const float x = i + 1 < n ? (float(i) + 0.5f) / float(n - 1) : 1.0f;
    t[size_t(i)] = tf.transparentOver(x, x);
  }
  return t;
}

bool sameEye(const farm::Vec3f& a, const farm::Vec3f& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
}  // namespace

const Decomposition& FrameRenderer::splitFor(const LoadedFrame& frame, const farm::Camera& cam,
                                             const std::vector<const farm::TransferTable*>& tables) {
  if (!balancer_) return *split_;
  PlanInputs inputs{cam.eye(), {frame.hold[0].ranges, frame.hold[1].ranges}, {}};
  for (const farm::TransferTable* t : tables) inputs.transparent.push_back(transparencyOf(*t));
  if (planned_ && sameEye(planned_->eye, inputs.eye) && planned_->ranges[0] == inputs.ranges[0] &&
      planned_->ranges[1] == inputs.ranges[1] && planned_->transparent == inputs.transparent)
    return *split_;
  std::shared_ptr<const BrickRanges> ranges = frame.hold[0].ranges;
  if (frame.hold[1].ranges) {  // a blend of two steps can take values of either
    auto both = std::make_shared<BrickRanges>(*ranges);
    for (size_t i = 0; i < both->lo.size(); ++i) {
      both->lo[i] = std::min(both->lo[i], frame.hold[1].ranges->lo[i]);
      both->hi[i] = std::max(both->hi[i], frame.hold[1].ranges->hi[i]);
    }
    ranges = both;
  }
  balancer_->setBrickRanges(ranges);
  split_ = &balancer_->plan(cam, tables);
  planned_ = std::move(inputs);
  ++plans_;
  return *split_;
}

void FrameRenderer::exchangeRenderTimes(double renderSeconds, bool learn) {
  // Every rank's render time: the imbalance of this frame, and what the
  // balancer learns for the next. Waiting here is waiting for the slowest.
  const RankFrame mine{renderSeconds, hashOf(*split_)};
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
  if (balancer_ && learn) {
    balancer_->learn(seconds);
    planned_.reset();  // the next plan reads what it learnt
  }
}

farm::PartialImage FrameRenderer::compositeInGroup(const farm::PartialImage& local, const farm::Camera& cam,
                                                   bool frameInSharedMemory, bool waitAsleep) {
  if (size_ == 1) return local.cropped({0, 0, cam.width(), cam.height()});
  // Sort-last: the k-d tree orders the boxes for this eye; rank numbers play no part.
  const std::vector<int> order = split_->visibilityOrder(worldToBrickCoords(cam.eye(), source_->info()));
  CompositeStats cs;
  // With shared memory the root's frame is in the window, where every rank
  // composites its tile: nothing is copied (it is valid until the next frame).
  farm::PartialImage frame;
  if (frameInSharedMemory && shared_ && shared_->usable() && rank_ == 0)
    frame = farm::PartialImage::borrowing(cam.width(), cam.height(), {0, 0, cam.width(), cam.height()},
                                          shared_->frameMemory(cam.width(), cam.height()));
  CompositeOptions options = composite_;
  options.waitAsleep = waitAsleep;
  compositeInto(group_, local, order, options, frame, &cs);
  stats_.compositeSeconds += cs.seconds;
  spdlog::debug("frame: composite ({}) {:.1f} ms (pack {:.1f}, wait {:.1f}, transfer {:.1f}, over {:.1f}), {} bytes out",
                cs.strategy, 1e3 * cs.seconds, 1e3 * cs.packSeconds, 1e3 * cs.waitSeconds, 1e3 * cs.transferSeconds,
                1e3 * cs.compositeSeconds, cs.bytesSent);
  return frame;
}

void FrameRenderer::prepare(const FrameRequest& req) {
  const LoadedFrame frame = loadFrame(req.time);
  if (req.curve >= 0) return;
  if (surfaces_) surfaces_->forStep(frame.nearestStep, *frame.nearestVolume);
  if (job_.scene.shadows) lightVolume(frame.nearestStep, req.ranges, tableFor(req.ranges, job_.quality));
}

farm::PartialImage FrameRenderer::render(const FrameRequest& req) {
  renderInPlace(req);
  // A frame in the shared window is copied (the next frame rewrites it); one of its own is handed over.
  if (frame_.borrowsPixels()) return frame_;
  return std::move(frame_);
}

farm::PartialImage& FrameRenderer::renderInPlace(const FrameRequest& req) {
  const farm::QualitySpec& quality = req.quality ? *req.quality : job_.quality;
  if (req.curve >= 0) {
    farm::PartialImage map = std::move(mapsOf(req, {curveTables(quality).at(size_t(req.curve))}).front());
    frame_ = size_ == 1 ? map.cropped({0, 0, req.width, req.height}) : std::move(map);  // the whole frame, as a colour image
    return frame_;
  }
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
  const farm::TransferTable& tf = tableFor(req.ranges, quality);
  if (job_.scene.shadows) fx.shadows = &lightVolume(frame.nearestStep, req.ranges, tf);
  const Decomposition& split = splitFor(frame, cam, {&tf});
  farm::RenderStats& counted = req.stats ? *req.stats : stats_;
  const double renderedBefore = counted.renderSeconds;
  // Collective (it may grow the shared memory): every rank renders the same request.
  SharedImages* const memory = partialsMemory();
  const farm::PixelMemory into = memory ? memory->partialMemory(req.width, req.height) : farm::PixelMemory{};
  const farm::PartialImage local =
      farm::renderPartial(frame.volume, cam, tf, settingsFor(req), split.box(rank_), counted, fx, into);
  if (size_ > 1 && !req.stats) exchangeRenderTimes(counted.renderSeconds - renderedBefore, req.teaches);
  frame_ = compositeInGroup(local, cam, /*frameInSharedMemory=*/true, req.waitAsleep);
  return frame_;
}

std::vector<farm::PartialImage> FrameRenderer::renderMaps(const FrameRequest& req) {
  return mapsOf(req, curveTables(req.quality ? *req.quality : job_.quality));
}

std::vector<farm::PartialImage> FrameRenderer::mapsOf(const FrameRequest& req, const std::vector<farm::TransferTable>& maps) {
  if (req.layers && size_ > 1)
    throw std::invalid_argument("depth layers need render groups of one rank (a box cannot know what lies in front of it)");
  const LoadedFrame frame = loadFrame(req.time);
  const farm::Camera cam = farm::makeCamera(req.view, source_->info(), req.width, req.height);
  std::vector<const farm::TransferTable*> tables;
  for (const farm::TransferTable& m : maps) tables.push_back(&m);
  const Decomposition& split = splitFor(frame, cam, tables);
  farm::RenderStats& counted = req.stats ? *req.stats : stats_;
  const double renderedBefore = counted.renderSeconds;
  // The maps keep the optical depth of the whole ray: no early termination.
  farm::RenderSettings settings = settingsFor(req);
  settings.earlyTermination = 1.0f;
  farm::MapLayers layers;
  if (req.layers) {
    const int n = job_.transfer.curves;
    for (size_t c = 0; c < maps.size(); ++c) layers.nodes.push_back(farm::GaussianTransfer::center(int(c), n));
    layers.nodeScale = float(n + 1);
    layers.runOpacity = farm::TransferTable::correctOpacity(farm::kRunVoxelOpacity, settings.step);
  }
  std::vector<farm::PartialImage> local = farm::renderMaps(frame.volume, cam, maps, settings, split.box(rank_), counted,
                                                           req.layers ? &layers : nullptr,
                                                           clip_.empty() ? nullptr : &clip_);
  if (size_ > 1 && !req.stats) exchangeRenderTimes(counted.renderSeconds - renderedBefore, req.teaches);
  if (req.layers) {
    // From the maps' rect to the whole frame.
    layers_.assign(maps.size(), std::vector<farm::MapLayer>(size_t(req.width) * req.height));
    const farm::Rect2i r = local.front().rect();
    for (size_t c = 0; c < maps.size(); ++c)
      for (int y = r.y0; y < r.y1; ++y)
        std::copy_n(&layers.pixels[c][size_t(y - r.y0) * r.width()], size_t(r.width()), &layers_[c][size_t(y) * req.width + r.x0]);
  }
  // One rank: the maps as rendered, each covering the volume's part of the
  // frame (get() is transparent elsewhere); a crop to the whole frame would
  // cost a copy per map and view (samples job: put() reads the rect).
  if (size_ == 1) return local;
  std::vector<farm::PartialImage> out;
  for (const farm::PartialImage& m : local) out.push_back(compositeInGroup(m, cam, /*frameInSharedMemory=*/false, req.waitAsleep));
  return out;
}

}  // namespace worker
