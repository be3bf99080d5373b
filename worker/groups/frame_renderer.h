// One render group's renderer: the ranks of `group` each hold a part of the
// volume (plus ghost layer) and render one frame together; the composited
// image arrives on the group's rank 0. Time steps are loaded once while they
// are needed (a small cache), never once per frame; with prefetch on, the
// next step loads on a background thread while a frame renders.
//
// With balance="view" (the default) the boxes are split anew for every frame
// by a ViewBalancer (worker/decomposition/view_balancer.h), and turn with the
// view below the nodes of the fixed split whose boxes the ranks can hold
// within their memory budget; with balance="static", or when the budget holds
// no more than a rank's own box, every rank keeps its fixed box.
#pragma once

#include <mpi.h>

#include <cmath>
#include <list>
#include <vector>
#include <memory>
#include <optional>

#include "farm/animation/time_sample.h"
#include "farm/image/image.h"
#include "farm/job/job_spec.h"
#include "farm/render/camera.h"
#include "farm/isosurface/scene_surfaces.h"
#include "farm/render/raycaster.h"
#include "farm/scene/clip_region.h"
#include "farm/shading/light.h"
#include "farm/shading/light_volume.h"
#include "farm/volume/volume_source.h"
#include "worker/compositing/compositor.h"
#include "worker/compositing/node_layout.h"
#include "worker/compositing/shared_images.h"
#include "worker/decomposition/decomposition.h"
#include "worker/decomposition/view_balancer.h"
#include "worker/groups/time_step_cache.h"

namespace worker {

struct FrameRequest {
  farm::OrbitView view;
  float time = 0;                          // fractional time step
  std::vector<farm::RangeSpec> ranges;     // Gaussian subranges (ignored by piecewise)
  int curve = -1;                          // >= 0: the opacity map of this curve alone
  int width = 0, height = 0;
  bool layers = false;                     // maps: also their depth layers (groups of one rank)
  // The accuracy estimate's renders (farm/accuracy, worker/jobs/job_accuracy.h):
  // this quality instead of the job's, and the counters kept apart from the
  // job's statistics (they are the estimate's cost). With `stats` a render is
  // not one of the job's frames: it teaches the balancer nothing and skips
  // the render-time exchange (and the job's imbalance figures); the
  // compositor's own synchronisation is all it waits for.
  std::optional<farm::QualitySpec> quality = std::nullopt;
  farm::RenderStats* stats = nullptr;
  // Wait for the group's slowest rank asleep once the own part is rendered
  // (the compositor's waits, mpi_waiting.h), not spinning: for the estimate's
  // small renders, whose CPU is the estimate's cost and whose wall time is a
  // small part of the job's.
  bool waitAsleep = false;
  // Pre-integration skips by the neighbouring bricks' whole ranges
  // (farm::RenderSettings::wholeBrickReach): the estimate's small renders
  // build no reach table over the volume (the same image).
  bool wholeBrickReach = false;
  // Whether its render time teaches the balancer the next frame's split. A
  // still's one output has no next frame: it does not, so the estimate after
  // it sees the split a first frame sees (its renders are the same as before it).
  bool teaches = true;
  // Only these pixels (farm::RenderSettings::only): a frame cut into stripes
  // across groups of one rank (frame_stripes.h). Empty: the whole frame.
  std::vector<farm::Rect2i> only = {};
};

class FrameRenderer {
 public:
  // Collective over `group`. `memoryBudgetPerRank` bounds what a rank holds
  // beyond its own box (0: measured, groupMemoryBudgetPerRank).
  FrameRenderer(MPI_Comm group, const farm::JobSpec& job, std::shared_ptr<const farm::VolumeSource> source,
                uint64_t memoryBudgetPerRank = 0);
  ~FrameRenderer();  // collective: frees the shared memory and communicators it made
  FrameRenderer(const FrameRenderer&) = delete;
  FrameRenderer& operator=(const FrameRenderer&) = delete;

  // Collective over the group. The premultiplied frame on group rank 0; an
  // empty image elsewhere. The caller owns it.
  farm::PartialImage render(const FrameRequest& request);
  // The same without a copy: on one node the frame lies in the group's shared
  // memory, where the ranks composited it, and the next render rewrites it.
  // For jobs that use each frame before they ask for the next.
  farm::PartialImage& renderInPlace(const FrameRequest& request);
  // Every curve's opacity map in one pass (sample images; request.curve is
  // ignored), composited like render(): on group rank 0, one per curve. A
  // map may cover only part of the frame (its rect): transparent elsewhere.
  // Each curve alone at peak opacity farm::kMapPeakOpacity, without early
  // termination (the maps store optical depth, farm/samples/map_coding.h).
  std::vector<farm::PartialImage> renderMaps(const FrameRequest& request);

  // Collective over the group: loads what a frame of `request` needs, as the
  // job's own frames load it (its time steps; the light volume of its ranges
  // for shadows; its isosurfaces), so that the accuracy estimate's renders can
  // measure their own work apart from the job's loading.
  void prepare(const FrameRequest& request);

  // Loads the next time step in the direction time moves while each frame
  // renders, when this rank's memory budget holds the steps the frame uses
  // plus one (the largest step loaded so far as the measure). The loading
  // thread calls no MPI. Local to this rank: frames are the same either way.
  void enablePrefetch(uint64_t memoryBudgetBytes);

  const farm::RenderStats& stats() const { return stats_; }
  // The volume this rank holds of time step `index` (loaded when needed).
  std::shared_ptr<const farm::BrickVolume> heldStep(int index) { return step(index); }
  // After renderMaps with request.layers: per curve, per pixel of the frame
  // (row-major), its depth layers (farm::MapLayer; nothing outside the maps' rect).
  const std::vector<std::vector<farm::MapLayer>>& mapLayers() const { return layers_; }
  // Time steps loaded so far (cache misses and prefetches): the proof that steps are not reloaded per frame.
  int loads() const { return int(cache_.stats().loads); }
  // Light volumes built for shadows (one per time step and ranges while they hold).
  int lightBuilds() const { return lightBuilds_; }
  // Time steps the renderer keeps: those of one frame (memory_model.h), and
  // one more where its memory budget has room for it.
  int stepsKept() const { return int(cache_.keep()); }
  const farm::Bounds3i& loadRegion() const { return loadRegion_; }
  // Nodes of the fixed split with at most this many ranks are split anew per
  // view (their ranks hold the node's box); 1: every box is fixed.
  int freeParts() const { return freeParts_; }
  // Per-view splits the balancer planned so far (not those kept, splitFor).
  int plans() const { return plans_; }
  // The split of the last frame rendered (the fixed one before the first).
  const Decomposition& split() const { return *split_; }
  // This rank's place in the group as the renderer numbers it: across nodes
  // each node's ranks are consecutive (rank 0 stays rank 0).
  int groupRank() const { return rank_; }
  MPI_Comm group() const { return group_; }
  int timesteps() const { return source_->timesteps(); }
  // The group's nodes, where it spans several and composites by "auto".
  const NodeLayout* nodes() const { return nodes_.get(); }
  const farm::VolumeInfo& info() const { return source_->info(); }
  int groupSize() const { return size_; }

 private:
  struct Step {
    int index;
    std::shared_ptr<const farm::BrickVolume> volume;
    std::shared_ptr<const BrickRanges> ranges;  // every brick's, gathered over the group (balancer only)
  };
  // The step's volume from the cache, and with a balancer its brick ranges
  // over the group (collective: computed on this thread when a frame first uses the step).
  Step cachedStep(int index);
  std::shared_ptr<const farm::BrickVolume> step(int index);
  void prefetchAfter(const farm::TimeSample& ts, float time);
  void syncLoadStats();
  struct LoadedFrame {
    farm::FrameVolume volume;
    int nearestStep = 0;                               // of a blended frame: the nearer of its two
    const farm::BrickVolume* nearestVolume = nullptr;
    Step hold[2];  // copies of the handles: they keep the steps while the frame renders
  };
  LoadedFrame loadFrame(float time);
  const farm::TransferTable& tableFor(const std::vector<farm::RangeSpec>& ranges, const farm::QualitySpec& quality);
  const std::vector<farm::TransferTable>& curveTables(const farm::QualitySpec& quality);
  farm::RenderSettings settingsFor(const FrameRequest& req) const;
  std::vector<farm::PartialImage> mapsOf(const FrameRequest& req, const std::vector<farm::TransferTable>& maps);
  // Data-parallel groups: this frame's split (per view with a balancer), and
  // after rendering, every rank's time (the imbalance, what the balancer learns).
  const Decomposition& splitFor(const LoadedFrame& frame, const farm::Camera& cam,
                                const std::vector<const farm::TransferTable*>& tables);
  // What the balancer's last plan was made of: the eye, the steps' brick
  // ranges and which values each table makes transparent (the plan reads no
  // more of them). The same inputs, with nothing learnt since, give the same
  // split: the accuracy estimate's renders of a view (other steps and
  // classifications, the same transparency) reuse it instead of planning again.
  struct PlanInputs {
    farm::Vec3f eye;
    std::shared_ptr<const BrickRanges> ranges[2];
    std::vector<std::vector<bool>> transparent;  // per table, per pair of entries
  };
  std::optional<PlanInputs> planned_;
  int plans_ = 0;
  void exchangeRenderTimes(double renderSeconds, bool learn = true);
  // `frameInSharedMemory`: the root's frame may borrow the shared window (one
  // frame per render); maps, several per call, get frames of their own.
  // `waitAsleep`: FrameRequest::waitAsleep.
  farm::PartialImage compositeInGroup(const farm::PartialImage& local, const farm::Camera& cam,
                                      bool frameInSharedMemory, bool waitAsleep = false);

  // The strategy and what it needs: shared memory on one node, the node layout across nodes.
  void setUpCompositing();
  // Where partials are rendered: memory this rank's node shares, or none.
  SharedImages* partialsMemory() const;

  MPI_Comm group_;
  MPI_Comm ownGroup_ = MPI_COMM_NULL;  // the group renumbered node by node, when it had to be
  int rank_ = 0, size_ = 1;
  const farm::JobSpec& job_;
  std::shared_ptr<const farm::VolumeSource> source_;
  farm::RenderSettings settings_;
  Decomposition decomposition_;  // the group's fixed k-d split by brick weights: one box per rank
  std::unique_ptr<ViewBalancer> balancer_;  // per-view splits (balance="view", freeParts_ > 1)
  const Decomposition* split_ = &decomposition_;
  int freeParts_ = 1;
  CompositeOptions composite_;
  // Partials rendered into memory the group's ranks share, where they are
  // composited in place (groups of one node, strategy auto or shared-memory).
  std::unique_ptr<SharedImages> shared_;
  // A group across nodes (strategy auto): its nodes, each with its own shared memory.
  std::unique_ptr<NodeLayout> nodes_;
  farm::Bounds3i loadRegion_;    // what this rank holds: its box (or its free node's), plus the ghost layer
  TimeStepCache cache_;          // two steps cover a blend
  std::list<std::pair<int, std::shared_ptr<const BrickRanges>>> ranges_;  // per step, most recent first (balancer only)
  bool prefetch_ = false;
  uint64_t prefetchBudget_ = 0;
  float lastTime_ = NAN;
  int direction_ = 1;            // +1: time moves forward
  bool prefetchRefused_ = false; // the budget said no once (logged once)
  double lightLoadSeconds_ = 0;  // shadows' coarse copies and light volumes, counted as loading
  farm::RenderStats stats_;
  farm::PartialImage frame_;  // the last frame of renderInPlace (may borrow shared_)
  std::vector<std::vector<farm::MapLayer>> layers_;  // per curve, the whole frame
  // The transfer functions of the last few renders (rebuilt only when the
  // ranges or the step change: pre-integration costs milliseconds, and the
  // accuracy checks' renders at other steps come between a job's frames) and
  // the curves' opacity maps, the most recent first.
  // Six: a still's image and the five renders of its estimate (four steps
  // of the reference stream and the image's own setting again).
  static constexpr size_t kBakedTables = 6;
  struct BakedTable {
    std::vector<farm::RangeSpec> ranges;
    farm::QualitySpec quality;
    std::unique_ptr<farm::TransferTable> table;
  };
  std::list<BakedTable> tables_;
  std::list<std::pair<farm::QualitySpec, std::vector<farm::TransferTable>>> curves_;
  // Scene effects, only what the job declares.
  farm::ClipRegion clip_;
  std::unique_ptr<farm::SceneSurfaces> surfaces_;
  // Shadows: the coarse copy of the whole step (every rank the same) and the
  // light volume of the last frame's step and ranges (whatever the quality).
  const farm::LightVolume& lightVolume(int step, const std::vector<farm::RangeSpec>& ranges,
                                       const farm::TransferTable& tf);
  std::list<std::pair<int, std::shared_ptr<const farm::CoarseVolume>>> coarse_;
  std::unique_ptr<farm::LightVolume> light_;
  int lightStep_ = -1;
  std::vector<farm::RangeSpec> lightRanges_;
  int lightBuilds_ = 0;
};

}  // namespace worker
