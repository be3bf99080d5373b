#include "farm/render/brick_intervals.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <stdexcept>

#include "farm/volume/brick_volume.h"

namespace farm {

namespace {

// The intersect context carries the span list: every box the ray crosses adds
// its span and the hit is never committed, so traversal visits them all.
struct SpanContext {
  RTCIntersectContext base;
  std::vector<std::pair<float, float>>* spans;
};

struct BoxSet {
  std::vector<Bounds3f> boxes;  // index space
};

void boundsFn(const RTCBoundsFunctionArguments* args) {
  const auto* set = static_cast<const BoxSet*>(args->geometryUserPtr);
  const Bounds3f& b = set->boxes[args->primID];
  *args->bounds_o = {b.lo.x, b.lo.y, b.lo.z, 0, b.hi.x, b.hi.y, b.hi.z, 0};
}

void intersectFn(const RTCIntersectFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;
  const auto* set = static_cast<const BoxSet*>(args->geometryUserPtr);
  const Bounds3f& b = set->boxes[args->primID];
  RTCRay& ray = reinterpret_cast<RTCRayHit*>(args->rayhit)->ray;
  float t0 = ray.tnear, t1 = ray.tfar;
  const float o[3] = {ray.org_x, ray.org_y, ray.org_z}, d[3] = {ray.dir_x, ray.dir_y, ray.dir_z};
  for (int a = 0; a < 3; ++a) {
    const float inv = 1.0f / d[a];
    float ta = (b.lo[a] - o[a]) * inv, tb = (b.hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 <= t1) reinterpret_cast<SpanContext*>(args->context)->spans->emplace_back(t0, t1);
}

}  // namespace

struct BrickIntervals::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  BoxSet set;
};

BrickIntervals::BrickIntervals(std::vector<Bounds3f> boxes) : impl_(std::make_unique<Impl>()) {
  impl_->set.boxes = std::move(boxes);
  impl_->device = rtcNewDevice("threads=1");  // built once per frame, small: no thread pool of its own
  if (!impl_->device) throw std::runtime_error("Embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  if (!impl_->set.boxes.empty()) {
    RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, unsigned(impl_->set.boxes.size()));
    rtcSetGeometryUserData(g, &impl_->set);
    rtcSetGeometryBoundsFunction(g, boundsFn, nullptr);
    rtcSetGeometryIntersectFunction(g, intersectFn);
    rtcCommitGeometry(g);
    rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(impl_->scene);
}

BrickIntervals::~BrickIntervals() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

void BrickIntervals::intersect(Vec3f o, Vec3f d, float tmin, float tmax,
                               std::vector<std::pair<float, float>>& spans) const {
  spans.clear();
  if (impl_->set.boxes.empty() || tmin > tmax) return;
  SpanContext ctx;
  rtcInitIntersectContext(&ctx.base);
  ctx.spans = &spans;
  RTCRayHit rh{};
  rh.ray = {o.x, o.y, o.z, tmin, d.x, d.y, d.z, 0, tmax, 0xffffffffu, 0, 0};
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx.base, &rh);
  std::sort(spans.begin(), spans.end());
  // Merge touching spans: neighbouring bricks share faces.
  size_t w = 0;
  for (size_t i = 0; i < spans.size(); ++i) {
    if (w > 0 && spans[i].first <= spans[w - 1].second) spans[w - 1].second = std::max(spans[w - 1].second, spans[i].second);
    else spans[w++] = spans[i];
  }
  spans.resize(w);
}

}  // namespace farm
