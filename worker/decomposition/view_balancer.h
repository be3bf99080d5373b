// Per-view balancing of a render group's boxes (docs/compositing.md,
// "Balancing data-parallel frames").
//
// A k-d split by view-independent brick weights leaves the ranks of a group
// unequally loaded for most views: bricks near the eye cover more pixels,
// bricks the transfer function makes transparent cost almost nothing, and a
// box behind another renders what the front box hides (sort-last loses early
// ray termination across boxes). So every frame is split anew, by
//
//   cost_b = density_b * visible_b * (d0 / distance_b)^2      per brick b
//
// - distance_b, from the eye to the brick's centre: its screen area, and so
//   the number of rays through it, falls with its square (d0: the eye's
//   distance to the volume's centre);
// - visible_b: 1 where the frame's transfer function gives the brick's value
//   range some opacity, else kSkippedBrickCost (rays only jump over it);
//   known when every brick's range is (setBrickRanges), else 1;
// - density_b, learned: it starts at the source's brick weights, and after a
//   frame the bricks of each box are rescaled by the box's measured time over
//   its estimate, so what the model misses (early termination inside a box,
//   per-ray costs, a rank on a busier core) is corrected in the next frame.
//
// The split turns with the view (SplitOptions::alignToView) below the nodes
// whose ranks hold their whole box: with `freeParts` >= the group size every
// rank holds the whole volume and the whole tree is free; with less, the top
// of the reference split stays (SplitOptions::freeParts). Every rank computes
// the same split from the same inputs: call plan() and learn() with the same
// values on all of them.
#pragma once

#include <memory>
#include <vector>

#include "farm/render/camera.h"
#include "farm/transfer/transfer_table.h"
#include "farm/volume/brick_volume.h"
#include "worker/decomposition/decomposition.h"

namespace worker {

// Per brick of the grid (x fastest): the value range it can produce; lo > hi
// where it is not known.
struct BrickRanges {
  std::vector<float> lo, hi;
};
// The ranges of the bricks `volume` holds whole (with their padding: what a
// renderer samples in them); the others are unknown (+inf, -inf), so that a
// minimum and maximum over the ranks of a group complete them.
BrickRanges brickRangesOf(const farm::BrickVolume& volume);

class ViewBalancer {
 public:
  // Cost of a brick the transfer function makes transparent, per cost of a visible one.
  static constexpr float kSkippedBrickCost = 0.05f;

  // `reference`: the view-independent split (of `brickWeights`), whose nodes
  // of at most `freeParts` parts the ranks below them hold whole.
  ViewBalancer(const farm::VolumeInfo& info, const std::vector<float>& brickWeights, const Decomposition& reference,
               int freeParts);

  // Every brick's value range (for the transparency term); optional.
  void setBrickRanges(std::shared_ptr<const BrickRanges> ranges) { ranges_ = std::move(ranges); }

  // The split for this frame: its boxes, and its visibility order for the eye.
  const Decomposition& plan(const farm::Camera& camera, const farm::TransferTable& tf) { return plan(camera, {&tf}); }
  // The same for several transfer functions at once (a samples job's opacity
  // maps): a brick is skipped only where every one of them is transparent.
  const Decomposition& plan(const farm::Camera& camera, const std::vector<const farm::TransferTable*>& tables);
  // After the frame: the render seconds of each box of the last plan (leaf order).
  void learn(const std::vector<double>& boxSeconds);

  // The estimated cost of each box of the last plan (same units as learn()'s
  // seconds once learning has calibrated them).
  std::vector<double> estimatedBoxCosts() const;
  // Per brick (x fastest), of the last plan.
  const std::vector<float>& brickCosts() const { return costs_; }
  const std::vector<float>& density() const { return density_; }

 private:
  farm::VolumeInfo info_;
  const Decomposition& reference_;
  int freeParts_;
  std::vector<float> density_;  // learned cost per brick (arbitrary scale)
  std::vector<float> costs_;    // per brick, of the last plan
  std::shared_ptr<const BrickRanges> ranges_;
  Decomposition last_;
};

}  // namespace worker
