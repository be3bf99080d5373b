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

// Everything fixed for one frame and one renderer.
template <class Access, bool kShade, bool kDepth>
struct Marcher {
  Access vol;
  const TransferTable& tf;
  Vec3f spacing;         // world size of a voxel
  Vec3f domainHi;        // dims - 1
  Bounds3i owned;        // bricks this renderer owns
  Vec3f ownedLo, ownedHi;  // owned bricks in index space, clipped to the domain
  float dt;              // world step
  float termination;     // accumulated opacity that ends the ray
  const BrickIntervals* intervals;  // null: skip transparent bricks by jumping over them
  bool skipTransparent;             // false: SpaceSkipping::None, every brick is sampled
  float xScale, xOffset;            // value -> normalised value, without a division per sample

  // March one ray given in index space: p(t) = o + t d, t in world units.
  // Sample-driven: each sample k of the global grid is classified by the brick
  // of its own floor(p), so ownership is exact whatever rounding does at brick
  // and box faces; transparent bricks are jumped over to their exit.
  void march(Vec3f o, Vec3f d, Vec3f dirWorld, RayResult& out, RenderStats& st) const {
    float tg0, tg1;  // the whole volume: defines the global sample grid
    if (!clipRay(o, d, {0, 0, 0}, domainHi, tg0, tg1)) return;
    float tb0, tb1;  // this renderer's box
    if (!clipRay(o, d, ownedLo, ownedHi, tb0, tb1)) return;
    ++st.rays;
    const int64_t kLast = int64_t(std::floor((tg1 - tg0) / dt));
    int64_t k = std::max<int64_t>(0, int64_t(std::ceil((std::max(tb0, tg0) - tg0) / dt)) - 1);
    const int64_t kEnd = std::min<int64_t>(kLast, int64_t(std::floor((std::min(tb1, tg1) - tg0) / dt)) + 1);
    if (intervals == nullptr) {
      marchRange(o, d, dirWorld, tg0, k, kEnd, out, st);
      return;
    }
    // Only the spans where the BVH of non-transparent bricks says there is something.
    thread_local std::vector<std::pair<float, float>> spans;
    intervals->intersect(o, d, std::max(tb0, tg0), std::min(tb1, tg1), spans);
    int64_t kNext = k;
    for (const auto& [s0, s1] : spans) {
      const int64_t a = std::max(kNext, int64_t(std::ceil((s0 - tg0) / dt)) - 1);
      const int64_t b = std::min(kEnd, int64_t(std::floor((s1 - tg0) / dt)) + 1);
      if (a > b) continue;
      if (marchRange(o, d, dirWorld, tg0, a, b, out, st)) return;
      kNext = b + 1;
    }
  }

  // Samples k..kEnd of the global grid; true when the ray terminated early.
  // The accumulators and counters are locals so that they stay in registers.
  bool marchRange(Vec3f o, Vec3f d, Vec3f dirWorld, float tg0, int64_t k, int64_t kEnd, RayResult& out,
                  RenderStats& st) const {
    const double stopT = 1.0 - double(termination);
    double cr = out.r, cg = out.g, cb = out.b, T = out.T;
    uint64_t samples = 0, skipped = 0, visited = 0;
    Vec3i current{-1, -1, -1};
    typename Access::Brick ref{};
    bool transparent = true, terminated = false;
    for (; k <= kEnd; ++k) {
      const float t = tg0 + float(k) * dt;
      const Vec3f p = o + d * t;
      if (!(p.x >= 0 && p.y >= 0 && p.z >= 0 && p.x <= domainHi.x && p.y <= domainHi.y && p.z <= domainHi.z))
        continue;
      const CellPoint c = CellPoint::ofNonNegative(p);  // p >= 0 was just checked
      const Vec3i bc = c.brick();
      if (bc != current) {
        if (!owned.contains(bc)) continue;  // another renderer's sample
        current = bc;
        ref = vol.brick(bc);
        float lo, hi;
        vol.range(ref, lo, hi);
        transparent = skipTransparent && tf.transparentOver(lo * xScale + xOffset, hi * xScale + xOffset);
        if (transparent) {
          ++skipped;  // exact: every sample in it adds zero opacity
          // Jump to the last sample before the brick's exit; it is re-examined.
          float e0, e1;
          const Vec3f blo = toFloat(bc) * float(kBrickSize), bhi = blo + Vec3f{8, 8, 8};
          if (clipRay(o, d, blo, bhi, e0, e1)) k = std::max(k, int64_t(std::floor((e1 - tg0) / dt)) - 1);
          continue;
        }
        ++visited;
      }
      if (transparent) continue;
      const float x = vol.sample(ref, c) * xScale + xOffset;  // normalised value
      ++samples;
      const StepSample s = tf.lookup(x);
      if (s.alpha <= 0) continue;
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
        // Linear in opacity within the step that crosses one half.
        if (before > 0.5 && T <= 0.5) out.halfDepth = t - dt + dt * float((before - 0.5) / (before - T));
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
};

template <class Access, bool kShade, bool kDepth>
PartialImage renderWith(const Access& access, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                        const Bounds3i& ownedIn, RenderStats& stats, std::vector<float>* depth) {
  const VolumeInfo& info = access.info();
  const Bounds3i owned = ownedIn.intersect({{0, 0, 0}, info.brickGrid()});
  const Vec3f domainHi = toFloat(info.dims - Vec3i{1, 1, 1});
  if (owned.empty()) return PartialImage(cam.width(), cam.height(), {});

  Marcher<Access, kShade, kDepth> m{access, tf, info.spacing, domainHi, owned, {}, {}, 0, s.earlyTermination, nullptr,
                             s.skipping != SpaceSkipping::None, info.normalise(1) - info.normalise(0), info.normalise(0)};
  for (int a = 0; a < 3; ++a) {
    m.ownedLo[a] = std::min(float(owned.lo[a] * kBrickSize), domainHi[a]);
    m.ownedHi[a] = std::min(float(owned.hi[a] * kBrickSize), domainHi[a]);
  }
  m.dt = s.step * info.unitLength();
  std::unique_ptr<BrickIntervals> bvh;
  if (s.skipping == SpaceSkipping::EmbreeBvh) {
    // Boxes of the owned bricks that are not transparent under this frame's transfer function.
    std::vector<Bounds3i> boxes;
    for (int z = owned.lo.z; z < owned.hi.z; ++z)
      for (int y = owned.lo.y; y < owned.hi.y; ++y)
        for (int x = owned.lo.x; x < owned.hi.x; ++x) {
          float lo, hi;
          access.range(access.brick({x, y, z}), lo, hi);
          if (!tf.transparentOver(info.normalise(lo), info.normalise(hi))) boxes.push_back({{x, y, z}, {x + 1, y + 1, z + 1}});
        }
    bvh = std::make_unique<BrickIntervals>(boxes);
    m.intervals = bvh.get();
  }

  // Screen footprint of the owned box.
  const Bounds3f world = info.worldBounds();
  const Bounds3f boxWorld{world.lo + m.ownedLo * info.spacing, world.lo + m.ownedHi * info.spacing};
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
        // To index space: p_index = (p_world - world.lo) / spacing, t stays world distance.
        const Vec3f o = (ray.origin - world.lo) / info.spacing;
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
