#include "farm/surfaces/surface_scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace farm {

// One hit the filter recorded.
struct RawHit {
  float t;
  uint32_t geom, prim;
  float u, v;
  Vec3f ng;
};

// The intersect context carries the queries of a ray or a packet, by ray id:
// every hit inside a ray's segment (and the clip spans) is recorded; only
// opaque ones are committed, which shrinks tfar so that Embree skips what lies
// behind them.
struct QueryContext {
  static constexpr int kRays = SurfaceScene::kPacket;
  RTCIntersectContext base;
  float t0[kRays], t1[kRays];  // the segments: hits in them are returned, opaque ones committed
  float recordFrom[kRays];     // hits from here to t0 are recorded only to find duplicates (see intersect)
  const std::vector<RaySpan>* spans[kRays];  // null: no clipping
  std::vector<RawHit>* hits[kRays];
};

namespace {

// What the filter needs of a geometry, found through its user pointer.
struct GeometryData {
  uint32_t surface = 0;
  bool opaque = false;
  bool clipped = false;
  bool tubes = false;
  std::vector<Vec3f> normals;  // per vertex of the built triangles, or empty (face normals)
  std::vector<std::array<uint32_t, 3>> triangles;  // built triangles (to interpolate normals)
};

// Two hits of one surface closer than this are one crossing: a ray through the
// shared edge of two triangles, or through the overlapping caps of two tubes.
inline float duplicateGap(float t) { return 1e-6f * (1 + std::fabs(t)); }

bool inSpans(const std::vector<RaySpan>& spans, float t) {
  for (const RaySpan& s : spans)
    if (t >= s.t0 && t < s.t1) return true;
  return false;
}

void filter(const RTCFilterFunctionNArguments* args) {
  const auto* ctx = reinterpret_cast<const QueryContext*>(args->context);
  const auto* g = static_cast<const GeometryData*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    // Embree may call a packet's filter with fewer lanes than the packet: the ray's id names its query.
    const unsigned r = RTCRayN_id(args->ray, args->N, i);
    const float t = RTCRayN_tfar(args->ray, args->N, i);
    const bool recorded =
        t >= ctx->recordFrom[r] && t < ctx->t1[r] && !(g->clipped && ctx->spans[r] && !inSpans(*ctx->spans[r], t));
    if (recorded)
      ctx->hits[r]->push_back({t, RTCHitN_geomID(args->hit, args->N, i), RTCHitN_primID(args->hit, args->N, i),
                            RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i),
                            {RTCHitN_Ng_x(args->hit, args->N, i), RTCHitN_Ng_y(args->hit, args->N, i),
                             RTCHitN_Ng_z(args->hit, args->N, i)}});
    if (!recorded || !g->opaque || t < ctx->t0[r]) args->valid[i] = 0;  // keep looking beyond it
  }
}

bool meets(const Bounds3f& a, const Bounds3f& b) {
  for (int k = 0; k < 3; ++k)
    if (a.hi[k] < b.lo[k] || a.lo[k] > b.hi[k]) return false;
  return true;
}

Bounds3f grownBy(const Bounds3f& b, float g) { return {b.lo - Vec3f{g, g, g}, b.hi + Vec3f{g, g, g}}; }

Bounds3f boundsOf(const std::vector<Surface>& surfaces) {
  Bounds3f box{{1e30f, 1e30f, 1e30f}, {-1e30f, -1e30f, -1e30f}};
  const auto take = [&](const Bounds3f& b) {
    for (int a = 0; a < 3; ++a) box.lo[a] = std::min(box.lo[a], b.lo[a]), box.hi[a] = std::max(box.hi[a], b.hi[a]);
  };
  for (const Surface& s : surfaces) {
    if (s.mesh && !s.mesh->empty())
      for (const Vec3f& p : s.mesh->positions) take({p, p});
    if (s.tubes && !s.tubes->empty()) take(s.tubes->bounds());
  }
  return grownBy(box, 1e-4f * (1 + length(box.extent())));
}

}  // namespace

struct SurfaceScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::atomic<int64_t> embreeBytes{0};
  std::vector<std::unique_ptr<GeometryData>> data;
  std::vector<const GeometryData*> byGeomId;
  SurfaceSceneOptions options;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
  static bool monitor(void* self, ssize_t bytes, bool) {
    static_cast<Impl*>(self)->embreeBytes += bytes;
    return true;
  }
};

SurfaceScene::SurfaceScene(std::vector<Surface> surfaces, SurfaceSceneOptions options)
    : impl_(std::make_unique<Impl>()), surfaces_(std::move(surfaces)), bounds_(boundsOf(surfaces_)) {
  impl_->options = std::move(options);
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw std::runtime_error("Embree: cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  rtcSetDeviceMemoryMonitorFunction(impl_->device, &Impl::monitor, impl_.get());
  impl_->scene = rtcNewScene(impl_->device);
  // Robust: no ray slips between two triangles that share an edge.
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_MEDIUM);

  // A primitive is built when its bounds meet the cull box, grown by a hair so
  // that rounding at the box's faces drops nothing a segment inside could hit.
  std::optional<Bounds3f> cull;
  if (impl_->options.cull) cull = grownBy(*impl_->options.cull, 1e-4f * (1 + length(impl_->options.cull->extent())));

  for (uint32_t s = 0; s < surfaces_.size(); ++s) {
    const Surface& surf = surfaces_[s];
    auto gd = std::make_unique<GeometryData>();
    gd->surface = s;
    gd->opaque = surf.opacity >= 1;
    gd->clipped = surf.clipped;
    RTCGeometry geom = nullptr;
    if (surf.mesh && !surf.mesh->empty()) {
      const TriangleMesh& m = *surf.mesh;
      // Keep the triangles that meet the cull box, with their vertices renumbered.
      std::vector<uint32_t> remap(m.positions.size(), UINT32_MAX);
      std::vector<Vec3f> positions;
      for (const auto& tri : m.triangles) {
        if (cull) {
          Bounds3f b{m.positions[tri[0]], m.positions[tri[0]]};
          for (uint32_t i : tri)
            for (int k = 0; k < 3; ++k) {
              b.lo[k] = std::min(b.lo[k], m.positions[i][k]);
              b.hi[k] = std::max(b.hi[k], m.positions[i][k]);
            }
          if (!meets(b, *cull)) continue;
        }
        std::array<uint32_t, 3> out;
        for (int c = 0; c < 3; ++c) {
          uint32_t& r = remap[tri[size_t(c)]];
          if (r == UINT32_MAX) {
            r = uint32_t(positions.size());
            positions.push_back(m.positions[tri[size_t(c)]]);
            if (!m.normals.empty()) gd->normals.push_back(m.normals[tri[size_t(c)]]);
          }
          out[size_t(c)] = r;
        }
        gd->triangles.push_back(out);
      }
      if (gd->triangles.empty()) continue;
      geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
      // Embree's own buffers are padded for its vector loads; ours would not be.
      auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                             sizeof(float) * 3, positions.size()));
      std::memcpy(vb, positions.data(), positions.size() * sizeof(Vec3f));
      auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                sizeof(uint32_t) * 3, gd->triangles.size()));
      std::memcpy(ib, gd->triangles.data(), gd->triangles.size() * sizeof(uint32_t) * 3);
      primitives_ += gd->triangles.size();
      if (gd->normals.empty()) gd->triangles.clear();  // only needed to interpolate normals
    } else if (surf.tubes && !surf.tubes->empty()) {
      const TubeSet& ts = *surf.tubes;
      std::vector<std::pair<Vec3f, Vec3f>> kept;
      for (const auto& seg : ts.segments) {
        Bounds3f b{{std::min(seg.first.x, seg.second.x), std::min(seg.first.y, seg.second.y), std::min(seg.first.z, seg.second.z)},
                   {std::max(seg.first.x, seg.second.x), std::max(seg.first.y, seg.second.y), std::max(seg.first.z, seg.second.z)}};
        if (cull && !meets(grownBy(b, ts.radius), *cull)) continue;
        kept.push_back(seg);
      }
      if (kept.empty()) continue;
      gd->tubes = true;
      geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE);
      auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                             sizeof(float) * 4, kept.size() * 2));
      auto* ib = static_cast<uint32_t*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, sizeof(uint32_t), kept.size()));
      // Every segment stands alone (no neighbours): round caps at both ends.
      auto* fb = static_cast<uint8_t*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_FLAGS, 0, RTC_FORMAT_UCHAR, sizeof(uint8_t), kept.size()));
      for (size_t i = 0; i < kept.size(); ++i) {
        const Vec3f a = kept[i].first, b = kept[i].second;
        const float v[8] = {a.x, a.y, a.z, ts.radius, b.x, b.y, b.z, ts.radius};
        std::memcpy(vb + 8 * i, v, sizeof v);
        ib[i] = uint32_t(2 * i);
        fb[i] = 0;
      }
      primitives_ += kept.size();
    } else {
      continue;
    }
    rtcSetGeometryUserData(geom, gd.get());
    rtcSetGeometryIntersectFilterFunction(geom, filter);
    rtcCommitGeometry(geom);
    const unsigned id = rtcAttachGeometry(impl_->scene, geom);
    rtcReleaseGeometry(geom);
    if (impl_->byGeomId.size() <= id) impl_->byGeomId.resize(id + 1, nullptr);
    impl_->byGeomId[id] = gd.get();
    impl_->data.push_back(std::move(gd));
  }
  rtcCommitScene(impl_->scene);
  const RTCError err = rtcGetDeviceError(impl_->device);
  if (err != RTC_ERROR_NONE) throw std::runtime_error("Embree: building the surface scene failed (error " + std::to_string(int(err)) + ")");
}

SurfaceScene::~SurfaceScene() = default;

size_t SurfaceScene::memoryBytes() const {
  size_t n = size_t(std::max<int64_t>(0, impl_->embreeBytes.load()));
  for (const auto& d : impl_->data) n += d->normals.size() * sizeof(Vec3f) + d->triangles.size() * sizeof(d->triangles[0]);
  return n;
}

// One ray's query in the context: its segment, where it records from, its clip spans.
void SurfaceScene::prepare(QueryContext& ctx, int r, const Ray& ray, float t0, float t1, RawHits& raw,
                           std::vector<RaySpan>& spans) const {
  raw.clear();
  ctx.t0[r] = t0;
  ctx.t1[r] = t1;
  // A hit is a duplicate when an earlier hit of its surface lies within
  // duplicateGap: look that far before t0 too, so that the decision depends on
  // the ray alone and not on where the segments are cut.
  ctx.recordFrom[r] = t0 - duplicateGap(t0);
  ctx.spans[r] = nullptr;
  const SurfaceSceneOptions& opt = impl_->options;
  if (!opt.clip.empty()) {
    // The spans the volume is clipped by: the same index-space ray, the same t.
    opt.clip.keptSpans(opt.frame.toIndex(ray.origin), ray.direction / opt.frame.spacing, ctx.recordFrom[r], t1, spans);
    ctx.spans[r] = &spans;
  }
  ctx.hits[r] = &raw;
}

// Embree compares t with tnear and tfar before its final division: widen the
// interval a little and let the filter decide on the t it reports.
static float queryMargin(float t0, float t1) { return 1e-5f * (1 + std::max(std::fabs(t0), std::fabs(t1))); }

void SurfaceScene::intersect(const Ray& ray, float t0, float t1, std::vector<SurfaceHit>& hits, MarchCounters& stats) const {
  hits.clear();
  if (primitives_ == 0 || !(t0 < t1)) return;
  thread_local RawHits raw;
  thread_local std::vector<RaySpan> spans;
  QueryContext ctx;
  rtcInitIntersectContext(&ctx.base);
  prepare(ctx, 0, ray, t0, t1, raw, spans);
  const float margin = queryMargin(t0, t1);
  RTCRayHit rh;
  rh.ray.org_x = ray.origin.x;
  rh.ray.org_y = ray.origin.y;
  rh.ray.org_z = ray.origin.z;
  rh.ray.tnear = std::max(0.0f, ctx.recordFrom[0] - margin);
  rh.ray.dir_x = ray.direction.x;
  rh.ray.dir_y = ray.direction.y;
  rh.ray.dir_z = ray.direction.z;
  rh.ray.time = 0;
  rh.ray.tfar = t1 + margin;
  rh.ray.mask = 0xffffffffu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx.base, &rh);
  ++stats.surfaceCalls;
  collect(raw, rh.hit.geomID != RTC_INVALID_GEOMETRY_ID ? rh.ray.tfar : t1, t0, hits, stats);
}

void SurfaceScene::intersectPacket(const Ray* rays, const float* t0, const float* t1, int n,
                                   std::vector<SurfaceHit>* hits, MarchCounters& stats) const {
  for (int r = 0; r < n; ++r) hits[r].clear();
  if (primitives_ == 0 || n <= 0) return;
  thread_local std::vector<RawHits> raw(kPacket);
  thread_local std::vector<std::vector<RaySpan>> spans(kPacket);
  QueryContext ctx;
  rtcInitIntersectContext(&ctx.base);
  ctx.base.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // a tile's rays, neighbours in the image
  alignas(64) int valid[kPacket];
  alignas(64) RTCRayHit16 rh;
  bool any = false;
  for (int r = 0; r < kPacket; ++r) {
    const bool on = r < n && t0[r] < t1[r];
    valid[r] = on ? -1 : 0;
    any |= on;
    const Ray& ray = rays[on ? r : 0];
    if (on) prepare(ctx, r, ray, t0[r], t1[r], raw[r], spans[r]);
    const float margin = on ? queryMargin(t0[r], t1[r]) : 0;
    rh.ray.org_x[r] = ray.origin.x;
    rh.ray.org_y[r] = ray.origin.y;
    rh.ray.org_z[r] = ray.origin.z;
    rh.ray.tnear[r] = on ? std::max(0.0f, ctx.recordFrom[r] - margin) : 0;
    rh.ray.dir_x[r] = ray.direction.x;
    rh.ray.dir_y[r] = ray.direction.y;
    rh.ray.dir_z[r] = ray.direction.z;
    rh.ray.time[r] = 0;
    rh.ray.tfar[r] = on ? t1[r] + margin : 0;
    rh.ray.mask[r] = 0xffffffffu;
    rh.ray.id[r] = unsigned(r);
    rh.ray.flags[r] = 0;
    rh.hit.geomID[r] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][r] = RTC_INVALID_GEOMETRY_ID;
  }
  if (!any) return;  // no segment: no Embree call
  rtcIntersect16(valid, impl_->scene, &ctx.base, &rh);
  for (int r = 0; r < n; ++r) {
    if (!valid[r]) continue;
    ++stats.surfaceCalls;
    collect(raw[r], rh.hit.geomID[r] != RTC_INVALID_GEOMETRY_ID ? rh.ray.tfar[r] : t1[r], t0[r], hits[r], stats);
  }
}

// A query's recorded hits, as intersect returns them: sorted, duplicates and
// what lies behind the first opaque one (at opaqueT) dropped.
void SurfaceScene::collect(RawHits& raw, float opaqueT, float t0, std::vector<SurfaceHit>& hits, MarchCounters& stats) const {
  if (raw.empty()) return;
  // Front to back; ties in a fixed order so that every renderer sorts alike.
  if (raw.size() > 1)
    std::sort(raw.begin(), raw.end(), [](const RawHit& a, const RawHit& b) {
      if (a.t != b.t) return a.t < b.t;
      if (a.geom != b.geom) return a.geom < b.geom;
      return a.prim < b.prim;
    });
  for (size_t i = 0; i < raw.size(); ++i) {
    const RawHit& h = raw[i];
    if (h.t > opaqueT) break;
    // A duplicate: the previous hit of its surface lies within duplicateGap
    // (a ray has few hits: look back rather than keep a table per surface).
    size_t j = i;
    while (j > 0 && raw[j - 1].geom != h.geom) --j;
    const bool duplicate = j > 0 && h.t - raw[j - 1].t <= duplicateGap(h.t);
    if (duplicate || h.t < t0) continue;
    const GeometryData& g = *impl_->byGeomId[h.geom];
    const Surface& s = surfaces_[g.surface];
    Vec3f n = h.ng;
    if (!g.normals.empty()) {
      const auto& tri = g.triangles[h.prim];
      const Vec3f smooth = g.normals[tri[0]] * (1 - h.u - h.v) + g.normals[tri[1]] * h.u + g.normals[tri[2]] * h.v;
      if (length(smooth) > 1e-6f) n = smooth;
    }
    hits.push_back({h.t, normalize(n), s.color, std::min(1.0f, std::max(0.0f, s.opacity)), g.surface});
    if (g.opaque) break;
  }
  stats.surfaceHits += hits.size();
}

}  // namespace farm
