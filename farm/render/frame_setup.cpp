#include "farm/render/frame_setup.h"

#include "farm/transfer/transfer_function.h"

namespace farm {

namespace {
// The job's classification decides whether the table carries its pre-integration.
TransferTable bakedFor(const JobSpec& job, const std::function<ColorAlpha(float)>& f) {
  TransferTable t(f, job.quality.step);
  if (job.quality.classification == Classification::PreIntegrated) t.preIntegrate();
  return t;
}
}  // namespace

std::function<ColorAlpha(float)> makeTransferFunction(const JobSpec& job, const std::vector<RangeSpec>& ranges) {
  if (job.transfer.kind == TransferKind::Piecewise) {
    return [tf = PiecewiseTransfer(job.transfer.points)](float x) { return tf(x); };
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
  return [tf = GaussianTransfer(n, job.transfer.sigma, colors, alphas)](float x) { return tf(x); };
}

TransferTable makeTransferTable(const JobSpec& job, const std::vector<RangeSpec>& ranges) {
  return bakedFor(job, makeTransferFunction(job, ranges));
}

TransferTable makeCurveTable(const JobSpec& job, int curve, float peakOpacity) {
  const GaussianTransfer tf = GaussianTransfer::singleCurve(job.transfer.curves, job.transfer.sigma, curve, peakOpacity);
  return bakedFor(job, [&](float x) { return tf(x); });
}

Camera makeCamera(const OrbitView& view, const VolumeInfo& info, int width, int height) {
  return Camera(view, info.worldBounds(), width, height);
}

OrbitView viewOf(const Keyframe& k) { return {k.azimuth, k.zenith, k.zoom, k.roll}; }

}  // namespace farm
