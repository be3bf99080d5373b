#include "farm/render/raycaster.h"

#include <tbb/blocked_range2d.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "farm/render/brick_intervals.h"
#include "farm/render/march_frame.h"
#include "farm/render/packet_tables.h"
#include "farm/render/pipelines.h"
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
  s.gradient = job.effects.gradient;
  s.marcher = job.marcher;
  return s;
}

int ghostVoxels(const RenderSettings& s) {
  int g = s.shading == Shading::Phong ? 2 : 1;
  if (s.classification == Classification::PreIntegrated) g = std::max(g, int(std::ceil(s.step * 0.5f)) + 1);
  return g;
}

namespace {

using march::Frame;

// The per-frame setup of one renderer: its owned bricks, the grid's step and
// the screen rectangle of its region.
struct FrameSetup {
  march::Setup setup;
  Rect2i rect;
  Vec3f voxelZero;
};

// False when the renderer owns nothing.
template <class Access>
bool setupOf(const Access& access, const Camera& cam, const RenderSettings& s, const Bounds3i& ownedIn, FrameSetup& f) {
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
             info.normalisation(),
             s.wholeBrickReach};
  if (!simd::countable(info, f.setup.dt))
    throw std::invalid_argument("step " + std::to_string(s.step) + " is too small for this volume: a ray would have "
                                "more than 2^30 pieces");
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
        // Skipping is on where the BVH is asked for: transparent as the brick table says.
        if (!march::transparentBrickOf(access, model, s, access.brick({x, y, z})))
          boxes.push_back(access.info().sampleRegion({{x, y, z}, {x + 1, y + 1, z + 1}}));
      }
  return std::make_unique<BrickIntervals>(std::move(boxes));
}

// The frame's steps (the second null without a blend).
template <class S>
std::array<const BrickVolume*, 2> stepsOf(const OneStep<S>& a) {
  return {a.s.v, nullptr};
}
template <class S>
std::array<const BrickVolume*, 2> stepsOf(const TwoSteps<S>& a) {
  return {a.a.v, a.b.v};
}
// The larger pool of the frame's steps.
template <class Access>
size_t storedBricks(const Access& a) {
  size_t n = 0;
  for (const BrickVolume* v : stepsOf(a))
    if (v) n = std::max(n, v->storedBricks());
  return n;
}

// A shaded frame with the precomputed gradient: the gradient channel of the
// bricks it shades (the owned bricks the brick table does not mark
// transparent: only their pieces are classified, so only they can be lit),
// in each step, built before any tile reads it; those built already are kept.
template <class Access, class Model>
void buildGradientChannel(const Frame<Access, Model>& f, const simd::PacketTables& tables, RenderStats& stats) {
  if constexpr (Model::kShaded) {
    if (f.model.gradient != Gradient::Precomputed) return;
    const auto start = std::chrono::steady_clock::now();
    const Bounds3i& o = f.s.owned;
    std::vector<Vec3i> shaded;
    size_t i = 0;
    for (int z = o.lo.z; z < o.hi.z; ++z)
      for (int y = o.lo.y; y < o.hi.y; ++y)
        for (int x = o.lo.x; x < o.hi.x; ++x, ++i)
          if (tables.bricks[i] != simd::PacketTables::kTransparent) shaded.push_back({x, y, z});
    for (const BrickVolume* v : stepsOf(f.vol))
      if (v) stats.gradientBricks += v->buildGradients(shaded);
    stats.gradientSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  } else {
    (void)f, (void)tables, (void)stats;
  }
}

// Marches a ray through every pixel of `rect` (those of RenderSettings::only
// in it) and hands it to `write(x, y, ray)`, in parallel over tiles, at the
// width the settings name (raycaster_simd.h): every width gives the same
// image within float rounding.
template <class Access, class Model, class Write>
void marchPixels(const Frame<Access, Model>& f, const Camera& cam, Vec3f voxelZero, const Rect2i& rect,
                 const RenderSettings& s, const typename Model::Ray& start, RenderStats& stats, Write&& write) {
  int marcher = simd::marcherOf(s.marcher);
  if (marcher != simd::kScalar && !simd::fits(storedBricks(f.vol))) marcher = simd::kScalar;  // 64-bit offsets
  const simd::TileMarcher<Access, Model> marchTile = simd::tileMarcher<Access, Model>(marcher);
  const simd::PacketTables tables = simd::packetTables(f);
  buildGradientChannel(f, tables, stats);
  tbb::combinable<MarchCounters> local;
  const int ts = std::max(4, s.tileSize);
  std::vector<Rect2i> windows;  // RenderSettings::only within `rect`
  if (s.only.empty()) windows.push_back(rect);
  for (const Rect2i& w : s.only)
    if (!w.intersect(rect).empty()) windows.push_back(w.intersect(rect));
  for (const Rect2i& window : windows) {
    tbb::parallel_for(tbb::blocked_range2d<int>(window.y0, window.y1, ts, window.x0, window.x1, ts),
                      [&](const tbb::blocked_range2d<int>& range) {
                        MarchCounters& st = local.local();
                        const Rect2i tile{range.cols().begin(), range.rows().begin(), range.cols().end(),
                                          range.rows().end()};
                        // Not a vector: its fill would copy whole map rays (Model::assign copies what is used).
                        thread_local std::unique_ptr<typename Model::Ray[]> rays;
                        thread_local size_t capacity = 0;
                        const size_t area = size_t(tile.area());
                        if (capacity < area) rays.reset(new typename Model::Ray[area]), capacity = area;
                        for (size_t i = 0; i < area; ++i) f.model.assign(rays[i], start);
                        marchTile(f, tables, cam, voxelZero, tile, rays.get(), st);
                        for (int y = tile.y0; y < tile.y1; ++y)
                          for (int x = tile.x0; x < tile.x1; ++x)
                            write(x, y, rays[size_t(y - tile.y0) * tile.width() + (x - tile.x0)]);
                      });
  }
  local.combine_each([&](const MarchCounters& st) { stats += st; });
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
  if (r.surfaces) {
    // Only where the surfaces are: a ray that misses their box (grown by a hair)
    // has no hit there, so it asks Embree nothing and the cut loses none.
    const IndexToWorld w = IndexToWorld::of(info);
    const Bounds3f b = r.surfaces->bounds();
    const Vec3f p = w.toIndex(b.lo), q = w.toIndex(b.hi);
    for (int a = 0; a < 3; ++a) {
      r.surfaceCell.lo[a] = std::max(r.surfaceCell.lo[a], std::min(p[a], q[a]));
      r.surfaceCell.hi[a] = std::min(r.surfaceCell.hi[a], std::max(p[a], q[a]));
    }
  }
  return r;
}

template <class Access, class Model>
PartialImage renderColor(const Access& access, const Model& model, const Camera& cam, const RenderSettings& s,
                         const Bounds3i& owned, RenderStats& stats, const march::RayEffects& fx, PixelMemory into) {
  FrameSetup fs;
  // With surfaces, a renderer whose bricks are all empty still owns its cell's hits.
  if (!setupOf(access, cam, s, owned, fs)) return PartialImage(cam.width(), cam.height(), {});
  Frame<Access, Model> f{access, model, fs.setup, nullptr, fx};
  std::unique_ptr<BrickIntervals> bvh;
  if (s.skipping == SpaceSkipping::EmbreeBvh) f.intervals = (bvh = visibleBrickBvh(access, model, fs.setup)).get();
  // With surfaces, the pixels that see the renderer's region or its cell of the surfaces' box.
  Rect2i rect = fs.rect;
  if (Model::kHits && fx.surfaceCell.lo.x <= fx.surfaceCell.hi.x && fx.surfaceCell.lo.y <= fx.surfaceCell.hi.y &&
      fx.surfaceCell.lo.z <= fx.surfaceCell.hi.z) {
    const Vec3f sp = access.info().spacing;
    const Rect2i cell = cam.screenRect({fs.voxelZero + fx.surfaceCell.lo * sp, fs.voxelZero + fx.surfaceCell.hi * sp});
    if (rect.empty()) rect = cell;
    else if (!cell.empty())
      rect = {std::min(rect.x0, cell.x0), std::min(rect.y0, cell.y0), std::max(rect.x1, cell.x1), std::max(rect.y1, cell.y1)};
  }
  PartialImage img(cam.width(), cam.height(), rect, into);
  if (img.rect().empty()) return img;
  marchPixels(f, cam, fs.voxelZero, img.rect(), s, typename Model::Ray{}, stats,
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
  FrameSetup fs;
  if (!setupOf(access, cam, s, owned, fs))
    return std::vector<PartialImage>(size_t(n), PartialImage(cam.width(), cam.height(), {}));
  Frame<Access, Model> f{access, model, fs.setup, nullptr, fx};
  std::unique_ptr<BrickIntervals> bvh;
  if (s.skipping == SpaceSkipping::EmbreeBvh) f.intervals = (bvh = visibleBrickBvh(access, model, fs.setup)).get();
  std::vector<PartialImage> maps;  // each built in place: a copy of a blank one costs as much again
  maps.reserve(size_t(n));
  for (int i = 0; i < n; ++i) maps.emplace_back(cam.width(), cam.height(), fs.rect);
  const Rect2i r = maps.front().rect();
  if (layers) layers->pixels.assign(size_t(n), std::vector<MapLayer>(size_t(r.area())));
  if (r.empty()) return maps;
  marchPixels(f, cam, fs.voxelZero, r, s, model.start(), stats, [&](int x, int y, const typename Model::Ray& res) {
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

// --- the frame's pipeline, chosen from pipelines.h's list --------------------

// Which access and model a frame asks for.
struct Choice {
  const FrameVolume* volume;
  Interpolation interpolation;
  Classification classification;
  bool shade = false, surfaces = false, depth = false;
};

template <class A>
bool accessMatches(const Choice& c) {
  if constexpr (A::kBlend) return c.volume->b != nullptr && decltype(A::a)::kInterpolation == c.interpolation;
  else return c.volume->b == nullptr && decltype(A::s)::kInterpolation == c.interpolation;
}
template <class A>
A accessOf(const FrameVolume& v) {
  if constexpr (A::kBlend) {
    using S = decltype(A::a);
    return A{S{v.a}, S{v.b}, v.blend};
  } else {
    using S = decltype(A::s);
    return A{S{v.a}};
  }
}
template <class M>
bool modelMatches(const Choice& c) {
  if (M::kPreIntegrated != (c.classification == Classification::PreIntegrated)) return false;
  if constexpr (M::kMaps) return M::kWithLayers == c.depth;
  else return M::kShaded == c.shade && M::kHits == c.surfaces;
}

// Calls f(access, model tag) with the frame's pipeline: the one listed
// access and model (a colour model, or with kMaps a maps model) the choice matches.
template <bool kMaps, class R, class F>
R withPipeline(const Choice& c, F&& f) {
  std::optional<R> out;
  pipelines::forEach(pipelines::Accesses{}, [&](auto accessTag) {
    using A = typename decltype(accessTag)::type;
    if (out || !accessMatches<A>(c)) return;
    pipelines::forEach(pipelines::Models{}, [&](auto modelTag) {
      using M = typename decltype(modelTag)::type;
      if constexpr (M::kMaps == kMaps) {
        if (!out && modelMatches<M>(c)) out.emplace(f(accessOf<A>(*c.volume), modelTag));
      }
    });
  });
  if (!out) throw std::logic_error("no pipeline for this frame (farm/render/pipelines.h)");
  return std::move(*out);
}

template <class Classify>
Classify classifyOf(const TransferTable& tf) {
  if constexpr (Classify::kPreIntegrated) return {&tf, &preIntegrationOf(tf)};
  else return {&tf};
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

PartialImage renderPartial(const FrameVolume& v, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                           const Bounds3i& owned, RenderStats& stats, const FrameEffects& effects, PixelMemory into) {
  const auto start = std::chrono::steady_clock::now();
  const VolumeInfo& info = v.a->info();
  const march::RayEffects fx = rayEffectsOf(effects, info, owned);
  const bool shade = s.shading == Shading::Phong;
  const march::Lighting light = march::Lighting::of(effects.light);
  // Shadows matter where something is lit: shaded samples or surfaces.
  const LightVolume* shadows = effects.shadows && (shade || fx.surfaces) ? effects.shadows : nullptr;
  const double stopT = 1.0 - double(s.earlyTermination);
  const Choice c{&v, s.interpolation, s.classification, shade, fx.surfaces != nullptr, false};
  // The trilinear cell's slopes need trilinear samples; nearest ones shade by central differences.
  const Gradient gradient = s.gradient == Gradient::Trilinear && s.interpolation != Interpolation::Trilinear
                                ? Gradient::CentralDifferences
                                : s.gradient;
  PartialImage img = withPipeline<false, PartialImage>(c, [&](const auto& access, auto modelTag) {
    using M = typename decltype(modelTag)::type;
    using Classify = std::decay_t<decltype(M::cls)>;
    const M model{classifyOf<Classify>(tf), stopT, light, shadows, gradient};
    return renderColor(access, model, cam, s, owned, stats, fx, into);
  });
  stats.renderSeconds += secondsSince(start);
  return img;
}

PartialImage render(const FrameVolume& v, const Camera& cam, const TransferTable& tf, const RenderSettings& s,
                    RenderStats& stats, const FrameEffects& effects) {
  return renderPartial(v, cam, tf, s, {{0, 0, 0}, v.a->brickGrid()}, stats, effects);
}

std::vector<PartialImage> renderMaps(const FrameVolume& v, const Camera& cam, const std::vector<TransferTable>& tfs,
                                     const RenderSettings& s, const Bounds3i& owned, RenderStats& stats,
                                     MapLayers* layers, const ClipRegion* clip) {
  const auto start = std::chrono::steady_clock::now();
  const int n = int(tfs.size());
  if (n < 1 || n > march::MapsModel<march::PointClassify, false>::kMaxMaps)
    throw std::invalid_argument("renderMaps: 1 to 64 maps, got " + std::to_string(n));
  march::RayEffects fx;
  if (clip && !clip->empty()) fx.clip = clip;
  const double stopT = 1.0 - double(s.earlyTermination);
  if (layers && int(layers->nodes.size()) != n)
    throw std::invalid_argument("renderMaps: layers need one node per map, got " + std::to_string(layers->nodes.size()));
  const Choice c{&v, s.interpolation, s.classification, false, false, layers != nullptr};
  auto out = withPipeline<true, std::vector<PartialImage>>(c, [&](const auto& access, auto modelTag) {
    using M = typename decltype(modelTag)::type;
    using Classify = std::remove_cv_t<std::remove_pointer_t<decltype(M::maps)>>;
    std::vector<Classify> classes;
    for (const TransferTable& t : tfs) classes.push_back(classifyOf<Classify>(t));
    M model{classes.data(), n, stopT};
    if (layers) model.nodes = layers->nodes.data(), model.nodeScale = layers->nodeScale, model.runOpacity = layers->runOpacity;
    return renderMapsWith(access, model, cam, s, owned, stats, layers, fx);
  });
  stats.renderSeconds += secondsSince(start);
  return out;
}

}  // namespace farm
