// One render group's renderer: the ranks of `group` each hold their box of the
// volume (plus ghost layer) and render one frame together; the composited
// image arrives on the group's rank 0. Time steps are loaded once while they
// are needed (a small cache), never once per frame.
#pragma once

#include <mpi.h>

#include <list>
#include <vector>
#include <memory>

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
#include "worker/decomposition/decomposition.h"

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
  FrameRenderer(MPI_Comm group, const farm::JobSpec& job, std::shared_ptr<const farm::VolumeSource> source);

  // Collective over the group. The premultiplied frame on group rank 0; an empty image elsewhere.
  farm::PartialImage render(const FrameRequest& request);
  // Every curve's opacity map in one pass (sample images; request.curve is
  // ignored), composited like render(): on group rank 0, one per curve.
  std::vector<farm::PartialImage> renderMaps(const FrameRequest& request);

  const farm::RenderStats& stats() const { return stats_; }
  // After a request with halfOpacityDepth: per pixel of the frame (row-major),
  // the ray distance from the eye where curve c's opacity first reaches 0.5, or -1.
  const std::vector<float>& halfOpacityDepth(int curve = 0) const { return depth_.at(size_t(curve)); }
  // Time steps loaded so far (cache misses): the proof that steps are not reloaded per frame.
  int loads() const { return loads_; }
  const farm::Bounds3i& loadRegion() const { return loadRegion_; }
  int groupRank() const { return rank_; }
  const farm::VolumeInfo& info() const { return source_->info(); }
  int groupSize() const { return size_; }

 private:
  std::shared_ptr<const farm::BrickVolume> step(int index);
  struct LoadedFrame {
    farm::FrameVolume volume;
    int nearestStep = 0;                               // of a blended frame: the nearer of its two
    const farm::BrickVolume* nearestVolume = nullptr;
    std::shared_ptr<const farm::BrickVolume> hold[2];  // keeps the steps while the frame renders
  };
  LoadedFrame loadFrame(float time);
  const farm::TransferTable& tableFor(const std::vector<farm::RangeSpec>& ranges);
  const std::vector<farm::TransferTable>& curveTables();
  std::vector<farm::PartialImage> mapsOf(const FrameRequest& req, const std::vector<farm::TransferTable>& maps);
  farm::PartialImage compositeInGroup(const farm::PartialImage& local, const farm::Camera& cam);

  MPI_Comm group_;
  int rank_ = 0, size_ = 1;
  const farm::JobSpec& job_;
  std::shared_ptr<const farm::VolumeSource> source_;
  farm::RenderSettings settings_;
  Decomposition decomposition_;  // the group's k-d split: one box per rank
  CompositeOptions composite_;
  farm::Bounds3i ownedBricks_;   // this rank's box
  farm::Bounds3i loadRegion_;    // its voxels plus the ghost layer
  std::list<std::pair<int, std::shared_ptr<const farm::BrickVolume>>> cache_;  // most recent first
  farm::RenderStats stats_;
  int loads_ = 0;
  std::vector<std::vector<float>> depth_;  // per curve, the whole frame
  // The transfer function of the last frame (rebuilt only when its ranges change:
  // pre-integration costs milliseconds) and the curves' opacity maps.
  std::vector<farm::RangeSpec> tableRanges_;
  std::unique_ptr<farm::TransferTable> table_;
  std::vector<farm::TransferTable> curves_;
  // Scene effects, only what the job declares.
  farm::ClipRegion clip_;
  std::unique_ptr<farm::SceneSurfaces> surfaces_;
  // Shadows: the coarse copy of the whole step (every rank the same) and the
  // light volume of the last frame's step and transfer function.
  const farm::LightVolume& lightVolume(int step, const farm::TransferTable& tf);
  std::list<std::pair<int, std::shared_ptr<const farm::CoarseVolume>>> coarse_;
  std::unique_ptr<farm::LightVolume> light_;
  int lightStep_ = -1;
  const farm::TransferTable* lightTable_ = nullptr;
};

}  // namespace worker
