#include "farm/render/raycaster.h"

#include <tbb/blocked_range2d.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "farm/render/brick_intervals.h"
#include "farm/render/volume_sampler.h"

namespace farm {

RenderSettings RenderSettings::fromJob(const JobSpec& job) {
  RenderSettings s;
  s.step = job.quality.step;
  s.earlyTermination = job.quality.earlyTermination;
  s.interpolation = job.quality.interpolation;
  s.shading = job.effects.shading;
  return s;
}

int ghostVoxels(const RenderSettings& s) { return s.shading == Shading::Phong ? 2 : 1; }

namespace {

// Slab test of a ray against an index-space box; false when it misses.
bool clipRay(Vec3f o, Vec3f d, Vec3f lo, Vec3f hi, float& t0, float& t1) {
  t0 = 0;
  t1 = std::numeric_limits<float>::max();
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    const float inv = 1.0f / d[a];
    float ta = (lo[a] - o[a]) * inv, tb = (hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

// Headlight Phong: two-sided, light and eye along the ray.
struct Phong {
  static constexpr float ka = 0.25f, kd = 0.65f, ks = 0.35f, shininess = 24.0f;
  static Color shade(Color c, Vec3f gradWorld, Vec3f rayDir) {
    const float g = length(gradWorld);
    if (!(g > 1e-12f)) return c;  // flat region: no normal, leave the colour as it is
    const float ndl = std::fabs(dot(gradWorld, rayDir)) / g;  // light = eye = -rayDir, half vector = light
    const float spec = ks * std::pow(ndl, shininess);
    const float diffuse = ka + kd * ndl;
    // Clamped to 1 so that every sample keeps colour <= alpha: otherwise a
    // partial image would need clamping that the whole image does not, and
    // P ranks would differ from one.
    return {clamp01(c.r * diffuse + spec), clamp01(c.g * diffuse + spec), clamp01(c.b * diffuse + spec)};
  }
};

struct RayResult {
  double r = 0, g = 0, b = 0, T = 1;  // premultiplied colour and transmittance
  float halfDepth = -1;               // ray distance where 1 - T first reaches 0.5 (depth effect)
};

// The global sample grid of one ray (docs/rendering.md, "Samples"): the ray's
// span [t0, t1] through the whole index domain, cut into segments of dt from
// t0, the last one shorter. Each segment is represented by the sample at its
// midpoint and weighs by its length, so the picture is continuous in the
// camera: no sample sits on a face, where rounding would keep or drop it, and
// a segment that grows from nothing adds nothing.
struct RayGrid {
  float t0 = 0, dt = 1;
  int64_t full = 0;        // segments of length dt
  float lastLength = 0;    // length of the last, shorter segment (0: none)
  float lastT = 0;         // its sample
  double lastFraction = 0;  // lastLength / dt

  RayGrid(float tg0, float tg1, float step) : t0(tg0), dt(step) {
    const double span = std::max(0.0, double(tg1) - double(tg0));
    full = int64_t(std::floor(span / dt));
    const double rest = std::clamp(span - double(full) * dt, 0.0, double(dt));
    lastLength = float(rest);
    lastFraction = rest / dt;
    lastT = t0 + float(double(full) * dt + 0.5 * rest);
  }
  int64_t last() const { return lastLength > 0 ? full : full - 1; }
  float sampleT(int64_t k) const { return k < full ? t0 + (float(k) + 0.5f) * dt : lastT; }
  float segmentStart(int64_t k) const { return t0 + float(k) * dt; }
  float segmentLength(int64_t k) const { return k < full ? dt : lastLength; }
  // Segments whose samples may lie in [ta, tb], with one of margin each side
  // for rounding (ownership is decided per sample, not by these bounds).
  int64_t firstFrom(float ta) const { return std::max<int64_t>(0, int64_t(std::ceil((ta - t0) / dt - 0.5f)) - 1); }
  int64_t lastUpTo(float tb) const { return std::min<int64_t>(last(), int64_t(std::floor((tb - t0) / dt - 0.5f)) + 1); }
};

// A step's colour and opacity for a segment of `fraction` of a full step:
// alpha_f = 1 - (1 - alpha)^f, colour scaled with it (premultiplied).
StepSample shortened(StepSample s, double fraction) {
  if (!(s.alpha > 0)) return s;
  const double a = s.alpha >= 1 ? 1.0 : -std::expm1(fraction * std::log1p(-s.alpha));
  const double k = a / s.alpha;
  return {float(s.r * k), float(s.g * k), float(s.b * k), a};
}

// Everything fixed for one frame and one renderer.
template <class Access, bool kShade, bool kDepth>
struct Marcher {
  Access vol;
  const TransferTable& tf;
  Vec3f spacing;         // world size of a voxel
  Vec3f centresHi;       // dims - 1: samples are clamped to the voxel centres [0, dims - 1]
  Bounds3f domain;       // the index domain [-1/2, dims - 1/2]
  Bounds3i owned;        // bricks this renderer owns
  Bounds3f ownedRegion;  // their samples' region in index space
  float dt;              // world step
  float termination;     // accumulated opacity that ends the ray
  const BrickIntervals* intervals;  // null: skip transparent bricks by jumping over them
  bool skipTransparent;             // false: SpaceSkipping::None, every brick is sampled
  Normalisation norm;               // value -> normalised value

  // March one ray given in index space: p(t) = o + t d, t in world units.
  // Sample-driven: each sample of the global grid is classified by the brick
  // of its own clamped floor(p), so ownership is exact whatever rounding does
  // at brick and box faces; transparent bricks are jumped over to their exit.
  void march(Vec3f o, Vec3f d, Vec3f dirWorld, RayResult& out, RenderStats& st) const {
    float tg0, tg1;  // the whole volume: defines the global sample grid
    if (!clipRay(o, d, domain.lo, domain.hi, tg0, tg1)) return;
    float tb0, tb1;  // this renderer's box
    if (!clipRay(o, d, ownedRegion.lo, ownedRegion.hi, tb0, tb1)) return;
    ++st.rays;
    const RayGrid grid(tg0, tg1, dt);
    const int64_t k = grid.firstFrom(std::max(tb0, tg0));
    const int64_t kEnd = grid.lastUpTo(std::min(tb1, tg1));
    if (intervals == nullptr) {
      marchRange(o, d, dirWorld, grid, k, kEnd, out, st);
      return;
    }
    // Only the spans where the BVH of non-transparent bricks says there is something.
    thread_local std::vector<std::pair<float, float>> spans;
    intervals->intersect(o, d, std::max(tb0, tg0), std::min(tb1, tg1), spans);
    int64_t kNext = k;
    for (const auto& [s0, s1] : spans) {
      const int64_t a = std::max(kNext, grid.firstFrom(s0));
      const int64_t b = std::min(kEnd, grid.lastUpTo(s1));
      if (a > b) continue;
      if (marchRange(o, d, dirWorld, grid, a, b, out, st)) return;
      kNext = b + 1;
    }
  }

  // Samples k..kEnd of the global grid; true when the ray terminated early.
  // The accumulators and counters are locals so that they stay in registers.
  bool marchRange(Vec3f o, Vec3f d, Vec3f dirWorld, const RayGrid& grid, int64_t k, int64_t kEnd, RayResult& out,
                  RenderStats& st) const {
    const double stopT = 1.0 - double(termination);
    double cr = out.r, cg = out.g, cb = out.b, T = out.T;
    uint64_t samples = 0, skipped = 0, visited = 0;
    Vec3i current{-1, -1, -1};
    typename Access::Brick ref{};
    bool transparent = true, terminated = false;
    for (; k <= kEnd; ++k) {
      const float t = grid.sampleT(k);
      const Vec3f p = clampToVoxelCentres(o + d * t, centresHi);
      const CellPoint c = CellPoint::ofNonNegative(p);
      const Vec3i bc = c.brick();
      if (bc != current) {
        if (!owned.contains(bc)) continue;  // another renderer's sample
        current = bc;
        ref = vol.brick(bc);
        float lo, hi;
        vol.range(ref, lo, hi);
        transparent = skipTransparent && tf.transparentOver(norm(lo), norm(hi));
        if (transparent) {
          ++skipped;  // exact: every sample in it adds zero opacity
          // Jump to the last sample before the brick's exit; it is re-examined.
          const Bounds3f region = sampleRegionOf(bc);
          float e0, e1;
          if (clipRay(o, d, region.lo, region.hi, e0, e1))
            k = std::max(k, int64_t(std::floor((e1 - grid.t0) / grid.dt - 0.5f)) - 1);
          continue;
        }
        ++visited;
      }
      if (transparent) continue;
      const float x = norm(vol.sample(ref, c));
      ++samples;
      StepSample s = tf.lookup(x);
      if (s.alpha <= 0) continue;
      if (k >= grid.full) s = shortened(s, grid.lastFraction);  // the last, shorter segment
      double r = s.r, g = s.g, bl = s.b;
      if constexpr (kShade) {
        ++st.gradients;
        const Vec3f grad{(vol.anywhere(p + Vec3f{1, 0, 0}) - vol.anywhere(p - Vec3f{1, 0, 0})) / spacing.x,
                         (vol.anywhere(p + Vec3f{0, 1, 0}) - vol.anywhere(p - Vec3f{0, 1, 0})) / spacing.y,
                         (vol.anywhere(p + Vec3f{0, 0, 1}) - vol.anywhere(p - Vec3f{0, 0, 1})) / spacing.z};
        const Color sc = Phong::shade(tf.color(x), grad, dirWorld);
        r = sc.r * s.alpha;
        g = sc.g * s.alpha;
        bl = sc.b * s.alpha;
      }
      cr += T * r;
      cg += T * g;
      cb += T * bl;
      const double before = T;
      T -= T * s.alpha;
      if constexpr (kDepth) {
        // Linear in opacity within the segment that crosses one half.
        if (before > 0.5 && T <= 0.5)
          out.halfDepth = grid.segmentStart(k) + grid.segmentLength(k) * float((before - 0.5) / (before - T));
      }
      if (T <= stopT) {
        terminated = true;
        break;
      }
    }
    out.r = cr;
    out.g = cg;
    out.b = cb;
    out.T = T;
    st.samples += samples;
    st.bricksSkipped += skipped;
    st.bricksVisited += visited;
    if constexpr (Access::kBlend) st.blendedSamples += samples;
    if (terminated) ++st.raysTerminatedEarly;
    return terminated;
  }

  Bounds3f sampleRegionOf(Vec3i b) const { return vol.info().sampleRegion({b, b + Vec3i{1, 1, 1}}); }
};

template <class Access, bool kShade, bool kDepth>
PartialImage renderWith(const Access& access, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                        const Bounds3i& ownedIn, RenderStats& stats, std::vector<float>* depth) {
  const VolumeInfo& info = access.info();
  const Bounds3i owned = ownedIn.intersect({{0, 0, 0}, info.brickGrid()});
  if (owned.empty()) return PartialImage(cam.width(), cam.height(), {});

  Marcher<Access, kShade, kDepth> m{access,
                                    tf,
                                    info.spacing,
                                    toFloat(info.dims - Vec3i{1, 1, 1}),
                                    info.indexDomain(),
                                    owned,
                                    info.sampleRegion(owned),
                                    s.step * info.unitLength(),
                                    s.earlyTermination,
                                    nullptr,
                                    s.skipping != SpaceSkipping::None,
                                    info.normalisation()};
  std::unique_ptr<BrickIntervals> bvh;
  if (s.skipping == SpaceSkipping::EmbreeBvh) {
    // Sample regions of the owned bricks that are not transparent under this frame's transfer function.
    std::vector<Bounds3f> boxes;
    for (int z = owned.lo.z; z < owned.hi.z; ++z)
      for (int y = owned.lo.y; y < owned.hi.y; ++y)
        for (int x = owned.lo.x; x < owned.hi.x; ++x) {
          float lo, hi;
          access.range(access.brick({x, y, z}), lo, hi);
          if (!tf.transparentOver(m.norm(lo), m.norm(hi))) boxes.push_back(m.sampleRegionOf({x, y, z}));
        }
    bvh = std::make_unique<BrickIntervals>(std::move(boxes));
    m.intervals = bvh.get();
  }

  // Screen footprint of the owned region.
  const Vec3f zero = info.voxelZeroWorld();
  const Bounds3f boxWorld{zero + m.ownedRegion.lo * info.spacing, zero + m.ownedRegion.hi * info.spacing};
  PartialImage img(cam.width(), cam.height(), cam.screenRect(boxWorld));
  const Rect2i r = img.rect();
  if constexpr (kDepth) depth->assign(size_t(r.area()), -1.0f);
  if (r.empty()) return img;

  tbb::combinable<RenderStats> local;
  const int ts = std::max(4, s.tileSize);
  tbb::parallel_for(tbb::blocked_range2d<int>(r.y0, r.y1, ts, r.x0, r.x1, ts), [&](const tbb::blocked_range2d<int>& tile) {
    RenderStats& st = local.local();
    for (int y = tile.rows().begin(); y < tile.rows().end(); ++y)
      for (int x = tile.cols().begin(); x < tile.cols().end(); ++x) {
        const Ray ray = cam.ray(x, y);
        // To index space: p_index = (p_world - voxel 0's centre) / spacing, t stays world distance.
        const Vec3f o = (ray.origin - zero) / info.spacing;
        const Vec3f d = ray.direction / info.spacing;
        RayResult res;
        m.march(o, d, ray.direction, res, st);
        const float a = float(1.0 - res.T);
        RGBA& px = img.at(x, y);
        if constexpr (kDepth) (*depth)[size_t(y - r.y0) * r.width() + (x - r.x0)] = res.halfDepth;
        // Rounding may leave colour a hair above alpha: clamp to the premultiplied invariant.
        px.a = std::clamp(a, 0.0f, 1.0f);
        px.r = std::clamp(float(res.r), 0.0f, px.a);
        px.g = std::clamp(float(res.g), 0.0f, px.a);
        px.b = std::clamp(float(res.b), 0.0f, px.a);
      }
  });
  local.combine_each([&](const RenderStats& st) { stats += st; });
  return img;
}

template <class Access>
PartialImage dispatchEffects(const Access& acc, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                             const Bounds3i& owned, RenderStats& stats, std::vector<float>* depth) {
  const bool shade = s.shading == Shading::Phong;
  if (depth) return shade ? renderWith<Access, true, true>(acc, cam, tf, s, owned, stats, depth)
                          : renderWith<Access, false, true>(acc, cam, tf, s, owned, stats, depth);
  return shade ? renderWith<Access, true, false>(acc, cam, tf, s, owned, stats, nullptr)
               : renderWith<Access, false, false>(acc, cam, tf, s, owned, stats, nullptr);
}

template <class S>
PartialImage dispatchVolume(const FrameVolume& v, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                            const Bounds3i& owned, RenderStats& stats, std::vector<float>* depth) {
  if (v.b) return dispatchEffects(TwoSteps<S>{S{v.a}, S{v.b}, v.blend}, cam, tf, s, owned, stats, depth);
  return dispatchEffects(OneStep<S>{S{v.a}}, cam, tf, s, owned, stats, depth);
}

}  // namespace

PartialImage renderPartial(const FrameVolume& v, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                           const Bounds3i& owned, RenderStats& stats, std::vector<float>* halfOpacityDepth) {
  const auto start = std::chrono::steady_clock::now();
  PartialImage img = s.interpolation == Interpolation::Nearest
                         ? dispatchVolume<NearestSampler>(v, cam, tf, s, owned, stats, halfOpacityDepth)
                         : dispatchVolume<TrilinearSampler>(v, cam, tf, s, owned, stats, halfOpacityDepth);
  stats.renderSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return img;
}

PartialImage render(const FrameVolume& v, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                    RenderStats& stats) {
  return renderPartial(v, cam, tf, s, {{0, 0, 0}, v.a->brickGrid()}, stats);
}

}  // namespace farm
