#include "farm/volume/generators.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <vector>

namespace farm {

namespace {
constexpr double kPiD = 3.14159265358979323846;

// Voxel index -> coordinate on [lo, hi].
inline double coord(int i, int n, double lo, double hi) { return lo + (hi - lo) * double(i) / double(n - 1); }

// One time step of a field over a box of voxels, ready to evaluate: its
// per-axis (or per-plane) terms are tabulated once, so a voxel costs a few
// multiplications instead of several sines and a square root.
class StepField {
 public:
  virtual ~StepField() = default;
  virtual float at(int i, int j, int k) const = 0;  // inside the box only
  // out[0 .. i1-i0) = at(i0 .. i1-1, j, k).
  virtual void row(int j, int k, int i0, int i1, float* out) const {
    for (int i = i0; i < i1; ++i) out[i - i0] = at(i, j, k);
  }
};

// A table of f(i) over [lo, hi) of one axis.
struct AxisTable {
  int lo = 0;
  std::vector<double> v;
  template <typename F>
  AxisTable(int lo_, int hi_, F f) : lo(lo_), v(size_t(std::max(hi_ - lo_, 0))) {
    for (int i = lo_; i < hi_; ++i) v[size_t(i - lo_)] = f(i);
  }
  double operator[](int i) const { return v[size_t(i - lo)]; }
};

class MarschnerLobbStep final : public StepField {
 public:
  MarschnerLobbStep(int n, const Bounds3i& box)
      : box_(box), z_(box.lo.z, box.hi.z, [n](int k) { return MarschnerLobb::zTerm(coord(k, n, -1, 1)); }) {
    const Vec3i e = box.extent();
    rho_.resize(size_t(e.x) * e.y);
    tbb::parallel_for(box.lo.y, box.hi.y, [&](int j) {
      for (int i = box.lo.x; i < box.hi.x; ++i)
        rho_[size_t(j - box.lo.y) * e.x + (i - box.lo.x)] = MarschnerLobb::rho(coord(i, n, -1, 1), coord(j, n, -1, 1));
    });
  }
  float at(int i, int j, int k) const override { return float(MarschnerLobb::combine(z_[k], rho(i, j))); }
  void row(int j, int k, int i0, int i1, float* out) const override {
    const double zt = z_[k];
    const double* r = &rho_[size_t(j - box_.lo.y) * box_.extent().x + (i0 - box_.lo.x)];
    for (int i = 0; i < i1 - i0; ++i) out[i] = float(MarschnerLobb::combine(zt, r[i]));
  }

 private:
  double rho(int i, int j) const { return rho_[size_t(j - box_.lo.y) * box_.extent().x + (i - box_.lo.x)]; }
  Bounds3i box_;
  AxisTable z_;
  std::vector<double> rho_;  // per (i, j) of the box
};

class TaylorGreenStep final : public StepField {
 public:
  TaylorGreenStep(int n, int step, const Bounds3i& box)
      : decay_(TaylorGreen::decay(step * TaylorGreen::kStepTime)),
        s_{axis(n, box.lo.x, box.hi.x, true), axis(n, box.lo.y, box.hi.y, true), axis(n, box.lo.z, box.hi.z, true)},
        c_{axis(n, box.lo.x, box.hi.x, false), axis(n, box.lo.y, box.hi.y, false), axis(n, box.lo.z, box.hi.z, false)} {}
  float at(int i, int j, int k) const override {
    return float(TaylorGreen::fromTrig(s_[0][i], c_[0][i], s_[1][j], c_[1][j], s_[2][k], c_[2][k], decay_));
  }
  void row(int j, int k, int i0, int i1, float* out) const override {
    const double sy = s_[1][j], cy = c_[1][j], sz = s_[2][k], cz = c_[2][k];
    for (int i = i0; i < i1; ++i) out[i - i0] = float(TaylorGreen::fromTrig(s_[0][i], c_[0][i], sy, cy, sz, cz, decay_));
  }

 private:
  static AxisTable axis(int n, int lo, int hi, bool sine) {
    return AxisTable(lo, hi, [n, sine](int i) {
      const double x = coord(i, n, 0, 2 * kPiD);
      return sine ? std::sin(x) : std::cos(x);
    });
  }
  double decay_;
  AxisTable s_[3], c_[3];
};

class SphereShellsStep final : public StepField {
 public:
  SphereShellsStep(int n, int step, int steps, const Bounds3i& box)
      : breathe_(SphereShells::breathe(step, steps)),
        sq_{square(n, box.lo.x, box.hi.x), square(n, box.lo.y, box.hi.y), square(n, box.lo.z, box.hi.z)} {}
  float at(int i, int j, int k) const override {
    return float(SphereShells::fromSquares(sq_[0][i] + sq_[1][j] + sq_[2][k], breathe_));
  }
  void row(int j, int k, int i0, int i1, float* out) const override {
    const double yy = sq_[1][j], zz = sq_[2][k];
    for (int i = i0; i < i1; ++i) out[i - i0] = float(SphereShells::fromSquares(sq_[0][i] + yy + zz, breathe_));
  }

 private:
  static AxisTable square(int n, int lo, int hi) {
    return AxisTable(lo, hi, [n](int i) {
      const double x = coord(i, n, -1, 1);
      return x * x;
    });
  }
  double breathe_;
  AxisTable sq_[3];
};

// A generator: a field over a cube of resolution^3 voxels, evaluated per
// time step over the box asked for.
class FieldSource final : public VolumeSource {
 public:
  using Field = std::function<std::unique_ptr<StepField>(int step, const Bounds3i& box)>;
  FieldSource(VolumeInfo info, int steps, Field f) : info_(std::move(info)), steps_(steps), field_(std::move(f)) {}
  int timesteps() const override { return steps_; }
  const VolumeInfo& info() const override { return info_; }
  std::shared_ptr<const BrickVolume> load(int step, const Bounds3i& region) const override {
    if (step < 0 || step >= steps_) throw std::out_of_range("time step " + std::to_string(step) + " of " + std::to_string(steps_));
    auto v = std::make_shared<BrickVolume>(info_, region);
    if (!v->loaded().empty()) {
      const std::unique_ptr<StepField> f = field_(step, v->loaded());
      v->fillRows([&](int j, int k, int i0, int i1, float* out) { f->row(j, k, i0, i1, out); }, v->loaded());
    }
    v->finalize();
    return v;
  }
  // Non-background share of 4^3 points per brick of step 0, plus a floor for crossing it.
  std::vector<float> brickWeights() const override {
    const Vec3i g = info_.brickGrid();
    const std::unique_ptr<StepField> f = field_(0, info_.voxelBounds());
    std::vector<float> w(size_t(g.volume()), 1.0f);
    tbb::parallel_for(0, g.z, [&](int bz) {
      for (int by = 0; by < g.y; ++by)
        for (int bx = 0; bx < g.x; ++bx) {
          int hits = 0;
          for (int s = 0; s < 64; ++s) {
            const int i = std::min(bx * kBrickSize + 1 + 2 * (s & 3), info_.dims.x - 1);
            const int j = std::min(by * kBrickSize + 1 + 2 * ((s >> 2) & 3), info_.dims.y - 1);
            const int k = std::min(bz * kBrickSize + 1 + 2 * (s >> 4), info_.dims.z - 1);
            hits += f->at(i, j, k) != info_.background;
          }
          w[(size_t(bz) * g.y + by) * g.x + bx] += float(hits) * float(kBrickSize * kBrickSize * kBrickSize) / 64.0f;
        }
    });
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

}  // namespace

double MarschnerLobb::rho(double x, double y) {
  const double r = std::sqrt(x * x + y * y);
  return std::cos(2.0 * kPiD * kFm * std::cos(kPiD * r / 2.0));
}

double MarschnerLobb::zTerm(double z) { return std::sin(kPiD * z / 2.0); }

double TaylorGreen::decay(double t) { return std::exp(-3.0 * kNu * t); }

double TaylorGreen::fromTrig(double sx, double cx, double sy, double cy, double sz, double cz, double decay) {
  const double w2 = cx * cx * sy * sy * sz * sz + sx * sx * cy * cy * sz * sz + 4.0 * sx * sx * sy * sy * cz * cz;
  return decay * std::sqrt(w2);
}

double TaylorGreen::value(double x, double y, double z, double t) {
  return fromTrig(std::sin(x), std::cos(x), std::sin(y), std::cos(y), std::sin(z), std::cos(z), decay(t));
}

double SphereShells::breathe(int step, int steps) {
  return 1.0 + 0.05 * std::sin(2.0 * kPiD * double(step) / double(std::max(steps, 1)));
}

double SphereShells::fromSquares(double r2, double breathe) {
  const double r = std::sqrt(r2) / breathe;
  static const double radii[] = {0.2, 0.4, 0.6, 0.8};
  const double half = 0.05;  // half thickness
  for (int s = 0; s < 4; ++s)
    if (std::fabs(r - radii[s]) <= half) return 0.25 * (s + 1);
  return 0.0;
}

std::unique_ptr<VolumeSource> makeMarschnerLobb(int n) {
  return std::make_unique<FieldSource>(cubeInfo("marschner-lobb", n, 0, 1), 1, [n](int, const Bounds3i& box) {
    return std::make_unique<MarschnerLobbStep>(n, box);
  });
}

std::unique_ptr<VolumeSource> makeTaylorGreen(int n, int steps) {
  if (steps < 1) throw std::invalid_argument("taylor-green: timesteps must be at least 1");
  return std::make_unique<FieldSource>(cubeInfo("taylor-green", n, 0, float(TaylorGreen::maxValue())), steps,
                                       [n](int step, const Bounds3i& box) {
                                         return std::make_unique<TaylorGreenStep>(n, step, box);
                                       });
}

std::unique_ptr<VolumeSource> makeSphereShells(int n, int steps) {
  if (steps < 1) throw std::invalid_argument("sphere-shells: timesteps must be at least 1");
  return std::make_unique<FieldSource>(cubeInfo("sphere-shells", n, 0, 1), steps, [n, steps](int step, const Bounds3i& box) {
    return std::make_unique<SphereShellsStep>(n, step, steps, box);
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

const char* generatorQuantity(DatasetSource source) {
  switch (source) {
    case DatasetSource::MarschnerLobb: return "Marschner-Lobb signal";
    case DatasetSource::TaylorGreen: return "vorticity magnitude";
    case DatasetSource::SphereShells: return "shell value";
    case DatasetSource::Vdb: break;
  }
  return "";
}

}  // namespace farm
