#include "farm/volume/generators.h"

#include <cmath>
#include <algorithm>
#include <functional>
#include <stdexcept>

namespace farm {

namespace {
constexpr double kPiD = 3.14159265358979323846;

// A generator: a field f(step, i, j, k) over a cube of resolution^3 voxels.
class FieldSource final : public VolumeSource {
 public:
  using Field = std::function<float(int step, int i, int j, int k)>;
  FieldSource(VolumeInfo info, int steps, Field f) : info_(std::move(info)), steps_(steps), field_(std::move(f)) {}
  int timesteps() const override { return steps_; }
  const VolumeInfo& info() const override { return info_; }
  std::shared_ptr<const BrickVolume> load(int step, const Bounds3i& region) const override {
    if (step < 0 || step >= steps_) throw std::out_of_range("time step " + std::to_string(step) + " of " + std::to_string(steps_));
    auto v = std::make_shared<BrickVolume>(info_, region);
    v->fill([&](int i, int j, int k) { return field_(step, i, j, k); });
    v->finalize();
    return v;
  }
  // Non-background share of 4^3 points per brick of step 0, plus a floor for crossing it.
  std::vector<float> brickWeights() const override {
    const Vec3i g = info_.brickGrid();
    std::vector<float> w(size_t(g.volume()), 1.0f);
    for (int bz = 0; bz < g.z; ++bz)
      for (int by = 0; by < g.y; ++by)
        for (int bx = 0; bx < g.x; ++bx) {
          int hits = 0;
          for (int s = 0; s < 64; ++s) {
            const int i = std::min(bx * kBrickSize + 1 + 2 * (s & 3), info_.dims.x - 1);
            const int j = std::min(by * kBrickSize + 1 + 2 * ((s >> 2) & 3), info_.dims.y - 1);
            const int k = std::min(bz * kBrickSize + 1 + 2 * (s >> 4), info_.dims.z - 1);
            hits += field_(0, i, j, k) != info_.background;
          }
          w[(size_t(bz) * g.y + by) * g.x + bx] += float(hits) * float(kBrickSize * kBrickSize * kBrickSize) / 64.0f;
        }
    return w;
  }

 private:
  VolumeInfo info_;
  int steps_;
  Field field_;
};

VolumeInfo cubeInfo(const std::string& name, int resolution, float vmin, float vmax) {
  if (resolution < 2) throw std::invalid_argument(name + ": resolution must be at least 2");
  VolumeInfo info;
  info.name = name;
  info.dims = {resolution, resolution, resolution};
  info.spacing = {1, 1, 1};
  info.valueMin = vmin;
  info.valueMax = vmax;
  info.background = 0;
  return info;
}

// Voxel index -> coordinate on [lo, hi].
inline double coord(int i, int n, double lo, double hi) { return lo + (hi - lo) * double(i) / double(n - 1); }
}  // namespace

double MarschnerLobb::value(double x, double y, double z) {
  const double r = std::sqrt(x * x + y * y);
  const double rho = std::cos(2.0 * kPiD * kFm * std::cos(kPiD * r / 2.0));
  return (1.0 - std::sin(kPiD * z / 2.0) + kAlpha * (1.0 + rho)) / (2.0 * (1.0 + kAlpha));
}

double TaylorGreen::value(double x, double y, double z, double t) {
  const double sx = std::sin(x), cx = std::cos(x), sy = std::sin(y), cy = std::cos(y), sz = std::sin(z),
               cz = std::cos(z);
  const double w2 = cx * cx * sy * sy * sz * sz + sx * sx * cy * cy * sz * sz + 4.0 * sx * sx * sy * sy * cz * cz;
  return std::exp(-3.0 * kNu * t) * std::sqrt(w2);
}

double SphereShells::value(double x, double y, double z, int step, int steps) {
  const double breathe = 1.0 + 0.05 * std::sin(2.0 * kPiD * double(step) / double(std::max(steps, 1)));
  const double r = std::sqrt(x * x + y * y + z * z) / breathe;
  static const double radii[] = {0.2, 0.4, 0.6, 0.8};
  const double half = 0.05;  // half thickness
  for (int s = 0; s < 4; ++s)
    if (std::fabs(r - radii[s]) <= half) return 0.25 * (s + 1);
  return 0.0;
}

std::unique_ptr<VolumeSource> makeMarschnerLobb(int n) {
  return std::make_unique<FieldSource>(cubeInfo("marschner-lobb", n, 0, 1), 1, [n](int, int i, int j, int k) {
    return float(MarschnerLobb::value(coord(i, n, -1, 1), coord(j, n, -1, 1), coord(k, n, -1, 1)));
  });
}

std::unique_ptr<VolumeSource> makeTaylorGreen(int n, int steps) {
  if (steps < 1) throw std::invalid_argument("taylor-green: timesteps must be at least 1");
  return std::make_unique<FieldSource>(cubeInfo("taylor-green", n, 0, float(TaylorGreen::maxValue())), steps,
                                       [n](int step, int i, int j, int k) {
                                         return float(TaylorGreen::value(coord(i, n, 0, 2 * kPiD), coord(j, n, 0, 2 * kPiD),
                                                                         coord(k, n, 0, 2 * kPiD),
                                                                         step * TaylorGreen::kStepTime));
                                       });
}

std::unique_ptr<VolumeSource> makeSphereShells(int n, int steps) {
  if (steps < 1) throw std::invalid_argument("sphere-shells: timesteps must be at least 1");
  return std::make_unique<FieldSource>(cubeInfo("sphere-shells", n, 0, 1), steps, [n, steps](int step, int i, int j, int k) {
    return float(SphereShells::value(coord(i, n, -1, 1), coord(j, n, -1, 1), coord(k, n, -1, 1), step, steps));
  });
}

}  // namespace farm

#include "farm/job/job_spec.h"

namespace farm {

std::unique_ptr<VolumeSource> makeGenerator(const DatasetSpec& d) {
  switch (d.source) {
    case DatasetSource::MarschnerLobb: return makeMarschnerLobb(d.resolution);
    case DatasetSource::TaylorGreen: return makeTaylorGreen(d.resolution, d.timesteps);
    case DatasetSource::SphereShells: return makeSphereShells(d.resolution, d.timesteps);
    case DatasetSource::Vdb: break;
  }
  throw std::invalid_argument("makeGenerator: dataset source=\"vdb\" is not a generator");
}

}  // namespace farm
