// Where a job's volume comes from: a built-in generator or OpenVDB files.
// A source knows its geometry and value range without loading voxels, and
// loads one time step's region (a rank's box plus ghost layer) on demand, so
// each rank holds only its own part.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/volume/brick_volume.h"

namespace farm {

class VolumeSource {
 public:
  virtual ~VolumeSource() = default;
  virtual int timesteps() const = 0;
  // Geometry and the value range of the whole series (one normalisation for all steps).
  virtual const VolumeInfo& info() const = 0;
  // The voxels of `region` (clamped to the volume) of one time step.
  virtual std::shared_ptr<const BrickVolume> load(int step, const Bounds3i& region) const = 0;
  std::shared_ptr<const BrickVolume> loadAll(int step) const { return load(step, info().voxelBounds()); }
  // Estimated work per brick (x fastest over info().brickGrid()), for balancing ranks.
  virtual std::vector<float> brickWeights() const;
  // What a user should know about the data (non-finite voxels, a background
  // inside the value range, ...), one sentence each; the caller logs them once.
  virtual std::vector<std::string> warnings() const { return {}; }
};

}  // namespace farm
