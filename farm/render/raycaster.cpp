#include "farm/render/raycaster.h"

#include <tbb/blocked_range2d.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "farm/render/brick_intervals.h"
#include "farm/render/marcher.h"
#include "farm/render/raycaster_simd.h"
#include "farm/render/volume_sampler.h"

namespace farm {

RenderSettings RenderSettings::fromJob(const JobSpec& job) {
  RenderSettings s;
  s.step = job.quality.step;
  s.earlyTermination = job.quality.earlyTermination;
  s.interpolation = job.quality.interpolation;
  s.classification = job.quality.classification;
  s.shading = job.effects.shading;
  return s;
}

int ghostVoxels(const RenderSettings& s) {
  int g = s.shading == Shading::Phong ? 2 : 1;
  if (s.classification == Classification::PreIntegrated) g = std::max(g, int(std::ceil(s.step * 0.5f)) + 1);
  return g;
}

namespace {

using march::Marcher;

// The per-frame setup of one renderer: its owned bricks, the grid's step and
// the screen rectangle of its region.
struct Frame {
  march::Setup setup;
  Rect2i rect;
  Vec3f voxelZero;
};

// False when the renderer owns nothing.
template <class Access>
bool frameOf(const Access& access, const Camera& cam, const RenderSettings& s, const Bounds3i& ownedIn, Frame& f) {
  const VolumeInfo& info = access.info();
  const Bounds3i owned = ownedIn.intersect({{0, 0, 0}, info.brickGrid()});
  if (owned.empty()) return false;
  f.setup = {info.spacing,
             toFloat(info.dims - Vec3i{1, 1, 1}),
             info.indexDomain(),
             owned,
             info.sampleRegion(owned),
             s.step * info.unitLength(),
             s.skipping != SpaceSkipping::None,
             info.normalisation()};
  f.voxelZero = info.voxelZeroWorld();
  const Bounds3f region = f.setup.ownedRegion;
  f.rect = cam.screenRect({f.voxelZero + region.lo * info.spacing, f.voxelZero + region.hi * info.spacing});
  return true;
}

// Sample regions of the owned bricks that the model does not make transparent (the BVH's boxes).
template <class Access, class Model>
std::unique_ptr<BrickIntervals> visibleBrickBvh(const Access& access, const Model& model, const march::Setup& s) {
  std::vector<Bounds3f> boxes;
  for (int z = s.owned.lo.z; z < s.owned.hi.z; ++z)
    for (int y = s.owned.lo.y; y < s.owned.hi.y; ++y)
      for (int x = s.owned.lo.x; x < s.owned.hi.x; ++x) {
        const auto b = access.brick({x, y, z});
        float lo, hi;
        if constexpr (Model::kPreIntegrated) access.dilatedRange(b, lo, hi);
        else access.range(b, lo, hi);
        if (!model.transparent(s.norm(lo), s.norm(hi)))
          boxes.push_back(access.info().sampleRegion({{x, y, z}, {x + 1, y + 1, z + 1}}));
      }
  return std::make_unique<BrickIntervals>(std::move(boxes));
}

// The larger pool of the frame's steps.
template <class S>
size_t storedBricks(const OneStep<S>& a) {
  return a.s.v->storedBricks();
}
template <class S>
size_t storedBricks(const TwoSteps<S>& a) {
  return std::max(a.a.v->storedBricks(), a.b.v->storedBricks());
}

// VOLFARM_MARCHER=scalar: the scalar reference for a whole process (benchmarks, the multi-rank tests).
bool scalarByEnvironment() {
  static const bool scalar = [] {
    const char* v = std::getenv("VOLFARM_MARCHER");
    return v != nullptr && std::string(v) == "scalar";
  }();
  return scalar;
}

// Marches a ray through every pixel of `rect` and hands it to `write(x, y,
// ray)`, in parallel over tiles: in SIMD packets where the settings, the CPU
// and the volume allow (raycaster_simd.h), else one by one through the scalar
// reference. Both give the same image within float rounding.
template <class Access, class Model, bool kSurfaces, class Write>
void marchPixels(const Marcher<Access, Model, kSurfaces>& m, const Camera& cam, Vec3f voxelZero, const Rect2i& rect,
                 const RenderSettings& s, const typename Model::Ray& start, RenderStats& stats, Write&& write) {
  std::optional<simd::Packets<Access, Model>> packets;
  if constexpr (!kSurfaces && simd::kPackets<Model>) {
    if (s.simd && !scalarByEnvironment() && m.intervals == nullptr &&
        simd::fits(storedBricks(m.vol), m.vol.info(), m.s.dt))
      packets.emplace(m);
  }
  const Vec3f spacing = m.vol.info().spacing;
  tbb::combinable<RenderStats> local;
  const int ts = std::max(4, s.tileSize);
  tbb::parallel_for(tbb::blocked_range2d<int>(rect.y0, rect.y1, ts, rect.x0, rect.x1, ts),
                    [&](const tbb::blocked_range2d<int>& range) {
                      RenderStats& st = local.local();
                      const Rect2i tile{range.cols().begin(), range.rows().begin(), range.cols().end(),
                                        range.rows().end()};
                      // Not a vector: its fill would copy whole map rays (Model::assign copies what is used).
                      thread_local std::unique_ptr<typename Model::Ray[]> rays;
                      thread_local size_t capacity = 0;
                      const size_t area = size_t(tile.area());
                      if (capacity < area) rays.reset(new typename Model::Ray[area]), capacity = area;
                      for (size_t i = 0; i < area; ++i) m.model.assign(rays[i], start);
                      if (packets) {
                        if constexpr (!kSurfaces && simd::kPackets<Model>)
                          packets->marchTile(cam, voxelZero, tile, rays.get(), st);
                      } else {
                        for (int y = tile.y0; y < tile.y1; ++y)
                          for (int x = tile.x0; x < tile.x1; ++x) {
                            const Ray ray = cam.ray(x, y);
                            // To index space: p_index = (p_world - voxel 0's centre) / spacing, t stays world distance.
                            m.march((ray.origin - voxelZero) / spacing, ray.direction / spacing, ray,
                                    rays[size_t(y - tile.y0) * tile.width() + (x - tile.x0)], st);
                          }
                      }
                      for (int y = tile.y0; y < tile.y1; ++y)
                        for (int x = tile.x0; x < tile.x1; ++x)
                          write(x, y, rays[size_t(y - tile.y0) * tile.width() + (x - tile.x0)]);
                    });
  local.combine_each([&](const RenderStats& st) { stats += st; });
}

// The effects of a ray for this renderer: clipping when declared, and the
// renderer's cell for surface hits (its bricks, extended to infinity at the
// domain's faces: geometry beyond the volume belongs to the outer boxes).
march::RayEffects rayEffectsOf(const FrameEffects& fx, const VolumeInfo& info, const Bounds3i& owned) {
  march::RayEffects r;
  if (fx.clip && !fx.clip->empty()) r.clip = fx.clip;
  if (fx.surfaces && !fx.surfaces->empty()) r.surfaces = fx.surfaces;
  const Vec3i grid = info.brickGrid();
  constexpr float kFar = 1e30f;
  for (int a = 0; a < 3; ++a) {
    r.surfaceCell.lo[a] = owned.lo[a] <= 0 ? -kFar : float(owned.lo[a] * kBrickSize);
    r.surfaceCell.hi[a] = owned.hi[a] >= grid[a] ? kFar : float(owned.hi[a] * kBrickSize);
  }
  return r;
}

template <class Access, class Model, bool kSurfaces>
PartialImage renderColor(const Access& access, const Model& model, const Camera& cam, const RenderSettings& s,
                         const Bounds3i& owned, RenderStats& stats, const march::RayEffects& fx, PixelMemory into) {
  Frame f;
  // With surfaces, a renderer whose bricks are all empty still owns its cell's hits.
  if (!frameOf(access, cam, s, owned, f)) return PartialImage(cam.width(), cam.height(), {});
  Marcher<Access, Model, kSurfaces> m{access, model, f.setup, nullptr, fx};
  std::unique_ptr<BrickIntervals> bvh;
  if (s.skipping == SpaceSkipping::EmbreeBvh) m.intervals = (bvh = visibleBrickBvh(access, model, f.setup)).get();
  // Surfaces may lie anywhere in the renderer's cell: then every pixel may see one.
  PartialImage img(cam.width(), cam.height(), kSurfaces ? Rect2i{0, 0, cam.width(), cam.height()} : f.rect, into);
  if (img.rect().empty()) return img;
  marchPixels(m, cam, f.voxelZero, img.rect(), s, typename Model::Ray{}, stats,
              [&](int x, int y, const typename Model::Ray& res) {
    // Rounding may leave colour a hair above alpha: clamp to the premultiplied invariant.
    RGBA& px = img.at(x, y);
    px.a = std::clamp(float(1.0 - res.T), 0.0f, 1.0f);
    px.r = std::clamp(float(res.r), 0.0f, px.a);
    px.g = std::clamp(float(res.g), 0.0f, px.a);
    px.b = std::clamp(float(res.b), 0.0f, px.a);
  });
  return img;
}

// A map's layers from the model's sums.
template <class Layers>
MapLayer layerOf(const Layers& l, int i, double T) {
  MapLayer m;
  constexpr double kMax = 1e30;  // T = 0: an opaque map
  m.tau = float(T > 0 ? std::min(kMax, -std::log(T)) : kMax);
  m.runTau = float(l.runT[i] > 0 ? std::min(kMax, -std::log(l.runT[i])) : kMax);
  if (l.runW[i] > 0) m.runDepth = float(l.runS[i] / l.runW[i]);
  if (l.restW[i] > 0) m.restDepth = float(l.restS[i] / l.restW[i]);
  const double opacity = 1 - T;  // the sum of what every piece added
  if (opacity > 0) m.up = float(std::min(1.0, l.up[i] / opacity)), m.down = float(std::min(1.0, l.down[i] / opacity));
  return m;
}

template <class Access, class Model>
std::vector<PartialImage> renderMapsWith(const Access& access, const Model& model, const Camera& cam,
                                         const RenderSettings& s, const Bounds3i& owned, RenderStats& stats,
                                         MapLayers* layers, const march::RayEffects& fx) {
  const int n = model.count;
  Frame f;
  if (!frameOf(access, cam, s, owned, f))
    return std::vector<PartialImage>(size_t(n), PartialImage(cam.width(), cam.height(), {}));
  Marcher<Access, Model> m{access, model, f.setup, nullptr, fx};
  std::unique_ptr<BrickIntervals> bvh;
  if (s.skipping == SpaceSkipping::EmbreeBvh) m.intervals = (bvh = visibleBrickBvh(access, model, f.setup)).get();
  std::vector<PartialImage> maps;  // each built in place: a copy of a blank one costs as much again
  maps.reserve(size_t(n));
  for (int i = 0; i < n; ++i) maps.emplace_back(cam.width(), cam.height(), f.rect);
  const Rect2i r = maps.front().rect();
  if (layers) layers->pixels.assign(size_t(n), std::vector<MapLayer>(size_t(r.area())));
  if (r.empty()) return maps;
  marchPixels(m, cam, f.voxelZero, r, s, model.start(), stats, [&](int x, int y, const typename Model::Ray& res) {
    for (int i = 0; i < n; ++i) {
      const float a = std::clamp(float(1.0 - res.T[i]), 0.0f, 1.0f);
      maps[size_t(i)].at(x, y) = {a, a, a, a};
      if constexpr (Model::kWithLayers)
        layers->pixels[size_t(i)][size_t(y - r.y0) * r.width() + (x - r.x0)] = layerOf(res.layers, i, res.T[i]);
    }
  });
  return maps;
}

const PreIntegratedTable& preIntegrationOf(const TransferTable& tf) {
  if (!tf.preIntegrated()) throw std::logic_error("pre-integrated classification needs TransferTable::preIntegrate()");
  return *tf.preIntegrated();
}

template <class Access, class Model>
PartialImage withSurfaces(const Access& acc, const Model& model, const Camera& cam, const RenderSettings& s,
                          const Bounds3i& owned, RenderStats& stats, const march::RayEffects& fx, PixelMemory into) {
  if (fx.surfaces) return renderColor<Access, Model, true>(acc, model, cam, s, owned, stats, fx, into);
  return renderColor<Access, Model, false>(acc, model, cam, s, owned, stats, fx, into);
}

template <class Access>
PartialImage dispatchColor(const Access& acc, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                           const Bounds3i& owned, RenderStats& stats, const FrameEffects& effects, PixelMemory into) {
  const double stopT = 1.0 - double(s.earlyTermination);
  const bool shade = s.shading == Shading::Phong;
  const march::Lighting light = march::Lighting::of(effects.light);
  const march::RayEffects fx = rayEffectsOf(effects, acc.info(), owned);
  // Shadows matter where something is lit: shaded samples or surfaces.
  const LightVolume* shadows = effects.shadows && (shade || fx.surfaces) ? effects.shadows : nullptr;
  const auto withClassify = [&](const auto& c) {
    using C = std::decay_t<decltype(c)>;
    using march::ColorModel;
    if (shadows) {
      if (shade) return withSurfaces(acc, ColorModel<C, true, true>{c, stopT, light, shadows}, cam, s, owned, stats, fx, into);
      return withSurfaces(acc, ColorModel<C, false, true>{c, stopT, light, shadows}, cam, s, owned, stats, fx, into);
    }
    if (shade) return withSurfaces(acc, ColorModel<C, true>{c, stopT, light}, cam, s, owned, stats, fx, into);
    return withSurfaces(acc, ColorModel<C, false>{c, stopT, light}, cam, s, owned, stats, fx, into);
  };
  if (s.classification == Classification::PreIntegrated)
    return withClassify(march::PreIntegratedClassify{&tf, &preIntegrationOf(tf)});
  return withClassify(march::PointClassify{&tf});
}

template <class Access, class Classify>
std::vector<PartialImage> dispatchMapsWith(const Access& acc, const std::vector<Classify>& c, const Camera& cam,
                                           const RenderSettings& s, const Bounds3i& owned, RenderStats& stats,
                                           MapLayers* layers, const march::RayEffects& fx) {
  const double stopT = 1.0 - double(s.earlyTermination);
  const int n = int(c.size());
  if (layers) {
    if (int(layers->nodes.size()) != n)
      throw std::invalid_argument("renderMaps: layers need one node per map, got " + std::to_string(layers->nodes.size()));
    const march::MapsModel<Classify, true> model{c.data(), n, stopT, layers->nodes.data(), layers->nodeScale,
                                                 layers->runOpacity};
    return renderMapsWith(acc, model, cam, s, owned, stats, layers, fx);
  }
  return renderMapsWith(acc, march::MapsModel<Classify, false>{c.data(), n, stopT}, cam, s, owned, stats, nullptr, fx);
}

template <class Access>
std::vector<PartialImage> dispatchMaps(const Access& acc, const Camera& cam, const std::vector<TransferTable>& tfs,
                                       const RenderSettings& s, const Bounds3i& owned, RenderStats& stats,
                                       MapLayers* layers, const ClipRegion* clip) {
  march::RayEffects fx;
  if (clip && !clip->empty()) fx.clip = clip;
  const int n = int(tfs.size());
  if (n < 1 || n > march::MapsModel<march::PointClassify, false>::kMaxMaps)
    throw std::invalid_argument("renderMaps: 1 to 64 maps, got " + std::to_string(n));
  if (s.classification == Classification::PreIntegrated) {
    std::vector<march::PreIntegratedClassify> c;
    for (const TransferTable& t : tfs) c.push_back({&t, &preIntegrationOf(t)});
    return dispatchMapsWith(acc, c, cam, s, owned, stats, layers, fx);
  }
  std::vector<march::PointClassify> c;
  for (const TransferTable& t : tfs) c.push_back({&t});
  return dispatchMapsWith(acc, c, cam, s, owned, stats, layers, fx);
}

// Calls f(access) with the frame's volume access: one step or two blended, trilinear or nearest.
template <class F>
auto withAccess(const FrameVolume& v, Interpolation interpolation, F&& f) {
  if (interpolation == Interpolation::Nearest) {
    if (v.b) return f(TwoSteps<NearestSampler>{NearestSampler{v.a}, NearestSampler{v.b}, v.blend});
    return f(OneStep<NearestSampler>{NearestSampler{v.a}});
  }
  if (v.b) return f(TwoSteps<TrilinearSampler>{TrilinearSampler{v.a}, TrilinearSampler{v.b}, v.blend});
  return f(OneStep<TrilinearSampler>{TrilinearSampler{v.a}});
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

PartialImage renderPartial(const FrameVolume& v, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                           const Bounds3i& owned, RenderStats& stats, const FrameEffects& effects, PixelMemory into) {
  const auto start = std::chrono::steady_clock::now();
  PartialImage img = withAccess(
      v, s.interpolation, [&](const auto& acc) { return dispatchColor(acc, cam, tf, s, owned, stats, effects, into); });
  stats.renderSeconds += secondsSince(start);
  return img;
}

PartialImage render(const FrameVolume& v, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                    RenderStats& stats, const FrameEffects& effects) {
  return renderPartial(v, cam, tf, s, {{0, 0, 0}, v.a->brickGrid()}, stats, effects);
}

std::vector<PartialImage> renderMaps(const FrameVolume& v, const Camera& cam, const std::vector<TransferTable>& maps,
                                     const RenderSettings& s, const Bounds3i& owned, RenderStats& stats,
                                     MapLayers* layers, const ClipRegion* clip) {
  const auto start = std::chrono::steady_clock::now();
  auto out = withAccess(v, s.interpolation,
                        [&](const auto& acc) { return dispatchMaps(acc, cam, maps, s, owned, stats, layers, clip); });
  stats.renderSeconds += secondsSince(start);
  return out;
}

}  // namespace farm
