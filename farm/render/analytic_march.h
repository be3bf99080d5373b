// The reference for a closed-form field: a plain front-to-back ray march of
// the field itself, no voxels, no bricks, no skipping, so that a render of
// the voxelised field can be measured against what the voxels stand for
// (tests/farm/marschner_lobb_test.cpp, bench/bench_accuracy.cpp).
#pragma once

#include <functional>

#include "farm/image/image.h"
#include "farm/render/camera.h"
#include "farm/transfer/transfer_table.h"
#include "farm/volume/brick_volume.h"

namespace farm {

// `field` maps a point of the cube [-1, 1]^3 that the voxel centres of `info`
// span to a normalised value; the outer half voxel of the volume's extent
// takes the value of the face (clamped). Steps of tf.step() voxels from the
// ray's entry into the world bounds; rows in parallel.
PartialImage marchAnalytic(const VolumeInfo& info, const TransferTable& tf, const Camera& cam,
                           const std::function<double(double, double, double)>& field);

}  // namespace farm
