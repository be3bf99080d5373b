#include "farm/render/frame_setup.h"

#include "farm/transfer/transfer_function.h"

namespace farm {

TransferTable makeTransferTable(const JobSpec& job, const std::vector<RangeSpec>& ranges) {
  const double dt = job.quality.step;
  if (job.transfer.kind == TransferKind::Piecewise) {
    const PiecewiseTransfer tf(job.transfer.points);
    return TransferTable([&](float x) { return tf(x); }, dt);
  }
  const int n = job.transfer.curves;
  std::vector<Color> colors(static_cast<size_t>(n));
  std::vector<float> alphas(size_t(n), 0.0f);
  for (int i = 0; i < n; ++i) colors[size_t(i)] = defaultCurveColor(i, n);
  for (const RangeSpec& r : ranges)
    if (r.index >= 0 && r.index < n) {
      colors[size_t(r.index)] = r.color;
      alphas[size_t(r.index)] = r.alpha;
    }
  const GaussianTransfer tf(n, job.transfer.sigma, colors, alphas);
  return TransferTable([&](float x) { return tf(x); }, dt);
}

TransferTable makeCurveTable(const JobSpec& job, int curve) {
  const GaussianTransfer tf = GaussianTransfer::singleCurve(job.transfer.curves, job.transfer.sigma, curve);
  return TransferTable([&](float x) { return tf(x); }, job.quality.step);
}

Camera makeCamera(const OrbitView& view, const VolumeInfo& info, int width, int height) {
  return Camera(view, info.worldBounds(), width, height);
}

OrbitView viewOf(const Keyframe& k) { return {k.azimuth, k.zenith, k.zoom, k.roll}; }

}  // namespace farm
