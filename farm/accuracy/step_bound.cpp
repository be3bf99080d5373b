#include "farm/accuracy/step_bound.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace farm {

double StepBound::pointStep() const {
  if (!(gradient > 0) || !std::isfinite(transferWidth)) return 16.0;
  return std::min(16.0, 2.0 * transferWidth / gradient);
}

double StepBound::preintegratedStep() const { return std::max(1.0, pointStep()); }

double transferWidth(const TransferTable& tf) {
  constexpr int n = TransferTable::kEntries;
  double peak = 0, slope = 0;
  for (int i = 0; i < n; ++i) {
    peak = std::max(peak, tf.voxelAlpha(i));
    if (i + 1 < n) slope = std::max(slope, std::fabs(tf.voxelAlpha(i + 1) - tf.voxelAlpha(i)) * double(n - 1));
  }
  if (!(peak > 0) || !(slope > 0)) return std::numeric_limits<double>::infinity();
  return peak / slope;
}

std::vector<float> brickGradients(const BrickVolume& volume) {
  const VolumeInfo& info = volume.info();
  const Normalisation norm = info.normalisation();
  const float unit = info.unitLength();
  const Vec3f scale{unit / info.spacing.x, unit / info.spacing.y, unit / info.spacing.z};
  std::vector<float> out(volume.storedBricks(), 0.0f);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, out.size()), [&](const tbb::blocked_range<size_t>& r) {
    float x[kPaddedVoxels];
    for (size_t id = r.begin(); id != r.end(); ++id) {
      const float* d = volume.brickData(int32_t(id));
      for (int i = 0; i < kPaddedVoxels; ++i) x[i] = std::clamp(norm(d[i]), 0.0f, 1.0f);
      float g2 = 0;
      for (int k = 0; k < kBrickSize; ++k)
        for (int j = 0; j < kBrickSize; ++j)
          for (int i = 0; i < kBrickSize; ++i) {
            const int at = (k * kPaddedSize + j) * kPaddedSize + i;
            const float dx = (x[at + 1] - x[at]) * scale.x, dy = (x[at + kPaddedSize] - x[at]) * scale.y,
                        dz = (x[at + kPaddedSize * kPaddedSize] - x[at]) * scale.z;
            g2 = std::max(g2, dx * dx + dy * dy + dz * dz);
          }
      out[id] = std::sqrt(g2);
    }
  });
  return out;
}

double largestGradient(const BrickVolume& volume, const std::vector<float>& gradients, const TransferTable& tf) {
  const Normalisation norm = volume.info().normalisation();
  double g = 0;
  for (size_t id = 0; id < gradients.size() && id < volume.storedBricks(); ++id) {
    const float lo = norm(volume.brickMin(int32_t(id))), hi = norm(volume.brickMax(int32_t(id)));
    if (tf.transparentOver(lo, hi)) continue;
    g = std::max(g, double(gradients[id]));
  }
  return g;
}

}  // namespace farm
