#include "farm/render/reference_march.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "farm/shading/blinn_phong.h"
#include "farm/shading/light.h"

namespace farm {

namespace {

struct V3 {
  double x, y, z;
  V3 operator+(V3 o) const { return {x + o.x, y + o.y, z + o.z}; }
  V3 operator-(V3 o) const { return {x - o.x, y - o.y, z - o.z}; }
  V3 operator*(double s) const { return {x * s, y * s, z * s}; }
  double operator[](int a) const { return a == 0 ? x : (a == 1 ? y : z); }
};
V3 of(Vec3f v) { return {v.x, v.y, v.z}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double norm(V3 a) { return std::sqrt(dot(a, a)); }

struct Rgb {
  double r = 0, g = 0, b = 0;
};

// The frame's volume in double: one step or two blended, trilinear or nearest,
// at a point clamped to the voxel centres.
struct Field {
  const FrameVolume* v;
  Interpolation interpolation;
  V3 hi;  // dims - 1

  double voxel(const BrickVolume& b, int i, int j, int k) const { return double(b.voxel({i, j, k})); }
  double at(const BrickVolume& b, V3 p) const {
    p = {std::clamp(p.x, 0.0, hi.x), std::clamp(p.y, 0.0, hi.y), std::clamp(p.z, 0.0, hi.z)};
    const int i = int(std::floor(p.x)), j = int(std::floor(p.y)), k = int(std::floor(p.z));
    const double fx = p.x - i, fy = p.y - j, fz = p.z - k;
    if (interpolation == Interpolation::Nearest) return voxel(b, i + (fx >= 0.5), j + (fy >= 0.5), k + (fz >= 0.5));
    double s = 0;
    for (int c = 0; c < 8; ++c) {
      const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
      const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz);
      if (w != 0) s += w * voxel(b, i + dx, j + dy, k + dz);
    }
    return s;
  }
  double operator()(V3 p) const {
    const double a = at(*v->a, p);
    return v->b ? a * (1.0 - v->blend) + at(*v->b, p) * v->blend : a;
  }
};

// Blinn-Phong in double (farm/shading/blinn_phong.h's model, written again).
Rgb shade(Rgb c, V3 n, V3 w, const LightSpec& spec, double visibility) {
  const double g = norm(n);
  if (!(g > 1e-12)) return c;
  const BlinnPhong P = BlinnPhong::of(spec);
  double ndl, ndh;
  Color L;
  if (spec.kind == LightKind::Scene) {
    const DirectionalLight dl = directionalLightOf(spec);
    L = dl.radiance;
    const V3 v = w * -1.0, l = of(dl.towards);
    const V3 nf = (dot(n, v) < 0 ? n * -1.0 : n) * (1.0 / g);
    ndl = std::max(0.0, dot(nf, l));
    const V3 h = l + v;
    const double hl = norm(h);
    ndh = ndl > 0 && hl > 0 ? std::max(0.0, dot(nf, h * (1.0 / hl))) : 0.0;
  } else {
    L = headlightOf(spec).radiance;
    ndl = ndh = std::fabs(dot(n, w)) / g;
  }
  const double spec_ = P.ks * std::pow(ndh, double(P.shininess));
  const auto ch = [&](double c, double radiance) {
    const double l = radiance * visibility;
    return std::clamp(c * (P.ka + P.kd * ndl * l) + spec_ * l, 0.0, 1.0);
  };
  return {ch(c.r, L.r), ch(c.g, L.g), ch(c.b, L.b)};
}

// The transfer table at x in double: premultiplied colour and opacity of a
// step, linear between entries; 0 in empty space.
struct Sample {
  Rgb c;
  double alpha = 0;
};
Sample pointSample(const TransferTable& tf, double x, Rgb* straight) {
  const double c = std::clamp(x, 0.0, 1.0) * (TransferTable::kEntries - 1);
  const int i = std::min(int(c), TransferTable::kEntries - 2);
  const double t = c - i;
  if (straight) {
    const Color a = tf.straight(i), b = tf.straight(i + 1);
    *straight = {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t};
  }
  if (TransferTable::isEmpty(float(x))) return {};
  const StepSample& a = tf.entries()[i];
  const StepSample& b = tf.entries()[i + 1];
  return {{a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t}, a.alpha + (b.alpha - a.alpha) * t};
}

}  // namespace

PartialImage marchInDouble(const FrameVolume& v, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                           const FrameEffects& fx) {
  const VolumeInfo& info = v.a->info();
  PartialImage img = PartialImage::full(cam.width(), cam.height());
  const Field field{&v, s.interpolation, of(toFloat(info.dims - Vec3i{1, 1, 1}))};
  const V3 spacing = of(info.spacing), zero = of(info.voxelZeroWorld());
  const double lo = info.normalisation().lo, invSpan = info.normalisation().invSpan;
  const double dt = double(s.step) * info.unitLength();
  const double stopT = 1.0 - double(s.earlyTermination);
  const bool shaded = s.shading == Shading::Phong;
  // It computes central differences, the reference the other gradients are
  // measured against (tests/farm/gradient_test.cpp): asked for another, it
  // would compare that with central differences without saying so.
  if (shaded && s.gradient != Gradient::CentralDifferences)
    throw std::invalid_argument("marchInDouble shades from central differences only: set RenderSettings::gradient");
  const bool pre = s.classification == Classification::PreIntegrated;
  const bool surfaces = fx.surfaces && !fx.surfaces->empty();
  const LightVolume* shadows = fx.shadows && (shaded || surfaces) ? fx.shadows : nullptr;
  const Bounds3f domain = info.indexDomain();
  const V3 eye = of(cam.eye());
  tbb::parallel_for(0, cam.height(), [&](int py) {
    std::vector<RaySpan> spans;
    std::vector<SurfaceHit> hits;
    RenderStats ignored;
    for (int px = 0; px < cam.width(); ++px) {
      // The camera's ray, then everything in double. Its direction and the
      // index-space ray given to the clip region and the surface query are
      // the loop's floats: where a ray runs almost parallel to a clip plane,
      // the last bit of its direction decides which side it keeps.
      const Ray ray = cam.ray(px, py);
      const V3 dir = of(ray.direction);
      const Vec3f of32 = (cam.eye() - info.voxelZeroWorld()) / info.spacing, df32 = ray.direction / info.spacing;
      const V3 o = {(eye.x - zero.x) / spacing.x, (eye.y - zero.y) / spacing.y, (eye.z - zero.z) / spacing.z};
      const V3 d = {dir.x / spacing.x, dir.y / spacing.y, dir.z / spacing.z};
      // The whole domain's span: it fixes the grid.
      double t0 = 0, t1 = std::numeric_limits<double>::max();
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        if (d[a] == 0) {
          inside = inside && o[a] >= domain.lo[a] && o[a] <= domain.hi[a];
          continue;
        }
        double ta = (domain.lo[a] - o[a]) / d[a], tb = (domain.hi[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta), t1 = std::min(t1, tb);
      }
      inside = inside && t0 <= t1;
      hits.clear();
      if (surfaces)
        fx.surfaces->intersect(ray, 0.0f, std::numeric_limits<float>::max(), hits, ignored);
      size_t nextHit = 0;
      Rgb C;
      double T = 1;
      bool done = false;
      const auto addHit = [&]() {
        const SurfaceHit& h = hits[nextHit++];
        const V3 p = o + d * double(h.t);
        const double vis = shadows ? shadows->visibility({float(p.x), float(p.y), float(p.z)}) : 1.0;
        const Rgb c = shade({h.color.r, h.color.g, h.color.b}, of(h.normal), dir, fx.light, vis);
        C.r += T * c.r * h.opacity, C.g += T * c.g * h.opacity, C.b += T * c.b * h.opacity;
        T *= 1.0 - double(h.opacity);
        done = T <= stopT || h.opacity >= 1.0f;
      };
      if (inside) {
        spans.clear();
        if (fx.clip && !fx.clip->empty())
          fx.clip->keptSpans(of32, df32, float(t0), float(t1), spans);
        else
          spans.push_back({float(t0), float(t1)});
        const auto value = [&](double t) { return (field(o + d * t) - lo) * invSpan; };
        for (const RaySpan& sp : spans) {
          const double a = std::max(double(sp.t0), t0), b = std::min(double(sp.t1), t1);
          if (!(b > a) || done) continue;
          for (int64_t k = int64_t(std::floor((a - t0) / dt)); !done && t0 + double(k) * dt < b; ++k) {
            const double s0 = std::max(a, t0 + double(k) * dt), s1 = std::min(b, t0 + double(k + 1) * dt);
            if (!(s1 > s0)) continue;
            const double mid = 0.5 * (s0 + s1), fraction = (s1 - s0) / dt;
            while (!done && nextHit < hits.size() && double(hits[nextHit].t) < mid) addHit();
            if (done) break;
            Sample smp;
            Rgb straight;
            if (pre) {
              const PreIntegratedTable::Segment seg =
                  tf.preIntegrated()->segment(float(value(s0)), float(value(s1)), tf.step() * fraction);
              straight = {seg.color.r, seg.color.g, seg.color.b};
              smp.alpha = seg.depth > 0 ? -std::expm1(-seg.depth) : 0.0;
              smp.c = {straight.r * smp.alpha, straight.g * smp.alpha, straight.b * smp.alpha};
            } else {
              smp = pointSample(tf, value(mid), &straight);
              if (fraction != 1 && smp.alpha > 0) {
                const double af = smp.alpha >= 1 ? 1.0 : 1.0 - std::pow(1.0 - smp.alpha, fraction);
                smp.c = {smp.c.r * af / smp.alpha, smp.c.g * af / smp.alpha, smp.c.b * af / smp.alpha};
                smp.alpha = af;
              }
            }
            if (!(smp.alpha > 0)) continue;
            if (shaded) {
              // Central differences of the reconstruction, one index voxel each side.
              const V3 p = o + d * mid;
              const V3 pc = {std::clamp(p.x, 0.0, field.hi.x), std::clamp(p.y, 0.0, field.hi.y),
                             std::clamp(p.z, 0.0, field.hi.z)};
              const auto diffAt = [&](V3 e, double h) { return (field(pc + e) - field(pc - e)) / h; };
              const V3 g = {diffAt({1, 0, 0}, spacing.x), diffAt({0, 1, 0}, spacing.y), diffAt({0, 0, 1}, spacing.z)};
              const double vis = shadows ? shadows->visibility({float(pc.x), float(pc.y), float(pc.z)}) : 1.0;
              const Rgb c = shade(straight, g, dir, fx.light, vis);
              smp.c = {c.r * smp.alpha, c.g * smp.alpha, c.b * smp.alpha};
            }
            C.r += T * smp.c.r, C.g += T * smp.c.g, C.b += T * smp.c.b;
            T *= 1.0 - smp.alpha;
            done = T <= stopT;
          }
        }
      }
      while (!done && nextHit < hits.size()) addHit();
      const double alpha = std::clamp(1.0 - T, 0.0, 1.0);
      img.at(px, py) = {float(std::clamp(C.r, 0.0, alpha)), float(std::clamp(C.g, 0.0, alpha)),
                        float(std::clamp(C.b, 0.0, alpha)), float(alpha)};
    }
  });
  return img;
}

}  // namespace farm
