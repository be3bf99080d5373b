// A bound on the step from the data, for the features the step estimate
// cannot see (docs/accuracy.md, "How the estimate works"). A classified
// feature thinner than 2h can be missed at h and at 2h alike, and then the two
// renders agree and read "converged". The classified signal alpha(v(x))
// changes with the transfer function's slope times the data's gradient
// (Bergner et al. 2006), so its narrowest feature along a ray is about
// width / gradient voxels: the transfer function's narrowest feature (in
// normalised value) over the largest normalised change per voxel among the
// bricks the transfer function does not make transparent.
#pragma once

#include <vector>

#include "farm/accuracy/quality_setting.h"
#include "farm/transfer/transfer_table.h"
#include "farm/volume/brick_volume.h"

namespace farm {

struct StepBound {
  double transferWidth = 1;  // alpha_max / max |d alpha / dx| of the per-voxel opacity (1.65 sigma for a Gaussian)
  double gradient = 0;       // largest normalised value change per voxel (of the smallest spacing)
  // Point sampling resolves a feature of that width when h <= 2 width /
  // gradient (a Gaussian of standard deviation s sampled at h = 2 s / 1.65 is
  // integrated to about 1 %). Pre-integration integrates the transfer function
  // exactly between two samples and only needs the data's own variation
  // resolved: one voxel, or the point bound when that is larger. At most 16.
  double pointStep() const;
  double preintegratedStep() const;
  double forClassification(Classification c) const {
    return c == Classification::PreIntegrated ? preintegratedStep() : pointStep();
  }
};

// alpha_max / max |d alpha / dx| over the table's per-voxel opacities
// (infinite for a transfer function without opacity).
double transferWidth(const TransferTable& tf);

// Per stored brick (by brick id): the largest normalised value change per
// voxel over its cells, by forward differences of values clamped to [0, 1]
// (a jump from empty space into the range crosses the transfer function from
// its end), scaled by the spacing to voxels of the smallest spacing.
std::vector<float> brickGradients(const BrickVolume& volume);

// The largest of `gradients` over the stored bricks whose value range the
// transfer function does not make transparent.
double largestGradient(const BrickVolume& volume, const std::vector<float>& gradients, const TransferTable& tf);

}  // namespace farm
