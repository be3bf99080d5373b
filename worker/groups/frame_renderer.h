// One render group's renderer: the ranks of `group` each hold a part of the
// volume (plus ghost layer) and render one frame together; the composited
// image arrives on the group's rank 0. Time steps are loaded once while they
// are needed (a small cache), never once per frame.
//
// With balance="view" (the default) the boxes are split anew for every frame
// by a ViewBalancer (worker/decomposition/view_balancer.h), and turn with the
// view below the nodes of the fixed split whose boxes the ranks can hold
// within their memory budget; with balance="static", or when the budget holds
// no more than a rank's own box, every rank keeps its fixed box.
#pragma once

#include <mpi.h>

#include <list>
#include <memory>

#include "farm/image/image.h"
#include "farm/job/job_spec.h"
#include "farm/render/camera.h"
#include "farm/render/raycaster.h"
#include "farm/volume/volume_source.h"
#include "worker/compositing/compositor.h"
#include "worker/decomposition/decomposition.h"
#include "worker/decomposition/view_balancer.h"

namespace worker {

struct FrameRequest {
  farm::OrbitView view;
  float time = 0;                          // fractional time step
  std::vector<farm::RangeSpec> ranges;     // Gaussian subranges (ignored by piecewise)
  int curve = -1;                          // >= 0: the opacity map of this curve alone
  int width = 0, height = 0;
  bool halfOpacityDepth = false;           // also the depth where opacity reaches 0.5 (groups of one rank)
};

class FrameRenderer {
 public:
  // Collective over `group`. `memoryBudgetPerRank` bounds what a rank holds
  // beyond its own box (0: measured, groupMemoryBudgetPerRank).
  FrameRenderer(MPI_Comm group, const farm::JobSpec& job, std::shared_ptr<const farm::VolumeSource> source,
                uint64_t memoryBudgetPerRank = 0);
  FrameRenderer(const FrameRenderer&) = delete;
  FrameRenderer& operator=(const FrameRenderer&) = delete;

  // Collective over the group. The premultiplied frame on group rank 0; an empty image elsewhere.
  farm::PartialImage render(const FrameRequest& request);

  const farm::RenderStats& stats() const { return stats_; }
  // After a request with halfOpacityDepth: per pixel of the frame (row-major),
  // the ray distance from the eye where the opacity first reaches 0.5, or -1.
  const std::vector<float>& halfOpacityDepth() const { return depth_; }
  // Time steps loaded so far (cache misses): the proof that steps are not reloaded per frame.
  int loads() const { return loads_; }
  const farm::Bounds3i& loadRegion() const { return loadRegion_; }
  // Nodes of the fixed split with at most this many ranks are split anew per
  // view (their ranks hold the node's box); 1: every box is fixed.
  int freeParts() const { return freeParts_; }
  // The split of the last frame rendered (the fixed one before the first).
  const Decomposition& split() const { return *split_; }
  int groupRank() const { return rank_; }
  const farm::VolumeInfo& info() const { return source_->info(); }
  int groupSize() const { return size_; }

 private:
  struct Step {
    int index;
    std::shared_ptr<const farm::BrickVolume> volume;
    std::shared_ptr<const BrickRanges> ranges;  // every brick's, gathered over the group (balancer only)
  };
  const Step& cachedStep(int index);

  MPI_Comm group_;
  int rank_ = 0, size_ = 1;
  const farm::JobSpec& job_;
  std::shared_ptr<const farm::VolumeSource> source_;
  farm::RenderSettings settings_;
  Decomposition decomposition_;  // the group's fixed k-d split by brick weights: one box per rank
  std::unique_ptr<ViewBalancer> balancer_;  // per-view splits (balance="view", freeParts_ > 1)
  const Decomposition* split_ = &decomposition_;
  int freeParts_ = 1;
  CompositeOptions composite_;
  farm::Bounds3i loadRegion_;    // what this rank holds: its box (or its free node's), plus the ghost layer
  std::list<Step> cache_;  // most recent first
  farm::RenderStats stats_;
  int loads_ = 0;
  std::vector<float> depth_;
};

}  // namespace worker
