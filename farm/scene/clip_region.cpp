#include "farm/scene/clip_region.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "farm/scene/scene_coordinates.h"

namespace farm {

ClipRegion::ClipRegion(std::vector<HalfSpace> planes, std::vector<Bounds3f> cutAways)
    : planes_(std::move(planes)), cutAways_(std::move(cutAways)) {
  // Unit normals, so that offsets and the slack of removesAll are distances.
  for (HalfSpace& h : planes_) {
    const float l = length(h.normal);
    if (l > 0) h = {h.normal / l, h.offset / l};
  }
}

ClipRegion ClipRegion::fromScene(const SceneSpec& scene, const VolumeInfo& info) {
  std::vector<HalfSpace> planes;
  for (const ClipPlaneSpec& c : scene.clipPlanes) {
    const Vec3f n = normalize(toIndexNormal(c.normal, c.coordinates, info));
    planes.push_back({n, dot(n, toIndexPoint(c.origin, c.coordinates, info))});
  }
  std::vector<Bounds3f> boxes;
  for (const CutAwaySpec& c : scene.cutAways) {
    const Vec3f a = toIndexPoint(c.min, c.coordinates, info), b = toIndexPoint(c.max, c.coordinates, info);
    boxes.push_back({{std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)},
                     {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}});
  }
  return ClipRegion(std::move(planes), std::move(boxes));
}

namespace {

bool insideBox(const Bounds3f& b, Vec3f p) {
  return p.x >= b.lo.x && p.y >= b.lo.y && p.z >= b.lo.z && p.x < b.hi.x && p.y < b.hi.y && p.z < b.hi.z;
}

// [a, b) where o + t d lies in lo <= p < hi; false when it never does.
bool boxSpan(const Bounds3f& box, Vec3f o, Vec3f d, float& a, float& b) {
  a = -std::numeric_limits<float>::infinity();
  b = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0) {
      if (o[k] < box.lo[k] || o[k] >= box.hi[k]) return false;
      continue;
    }
    float ta = (box.lo[k] - o[k]) / d[k], tb = (box.hi[k] - o[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    a = std::max(a, ta);
    b = std::min(b, tb);
  }
  return a < b;
}

// Vertices of the polytope {p : n_i . p >= c_i + slack for every constraint},
// enumerated from the intersections of every three constraint planes (few
// constraints: a job has at most a handful of clip planes).
std::vector<Vec3f> polytopeVertices(const std::vector<HalfSpace>& hs, double slack) {
  struct D3 {
    double x, y, z;
  };
  auto d3 = [](Vec3f v) { return D3{v.x, v.y, v.z}; };
  auto dotD = [](D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; };
  auto crossD = [](D3 a, D3 b) { return D3{a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; };
  std::vector<Vec3f> out;
  const size_t n = hs.size();
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      for (size_t k = j + 1; k < n; ++k) {
        const D3 a = d3(hs[i].normal), b = d3(hs[j].normal), c = d3(hs[k].normal);
        const D3 bc = crossD(b, c), ca = crossD(c, a), ab = crossD(a, b);
        const double det = dotD(a, bc);
        if (std::fabs(det) < 1e-9) continue;
        const double ci = hs[i].offset + slack, cj = hs[j].offset + slack, ck = hs[k].offset + slack;
        const D3 p{(ci * bc.x + cj * ca.x + ck * ab.x) / det, (ci * bc.y + cj * ca.y + ck * ab.y) / det,
                   (ci * bc.z + cj * ca.z + ck * ab.z) / det};
        bool feasible = true;
        for (const HalfSpace& h : hs)
          feasible = feasible && dotD(d3(h.normal), p) >= h.offset + slack - 1e-9 * (1 + std::fabs(h.offset));
        if (feasible) out.push_back({float(p.x), float(p.y), float(p.z)});
      }
  return out;
}

}  // namespace

bool ClipRegion::keeps(Vec3f p) const {
  for (const HalfSpace& h : planes_)
    if (!h.keeps(p)) return false;
  for (const Bounds3f& b : cutAways_)
    if (insideBox(b, p)) return false;
  return true;
}

void ClipRegion::keptSpans(Vec3f o, Vec3f d, float t0, float t1, std::vector<RaySpan>& spans) const {
  spans.clear();
  float lo = t0, hi = t1;
  for (const HalfSpace& h : planes_) {
    const float nd = dot(h.normal, d), gap = h.offset - dot(h.normal, o);
    if (nd > 0) lo = std::max(lo, gap / nd);
    else if (nd < 0) hi = std::min(hi, gap / nd);
    else if (gap > 0) return;  // parallel and on the removed side
  }
  if (!(lo < hi)) return;
  spans.push_back({lo, hi});
  for (const Bounds3f& box : cutAways_) {
    float a, b;
    if (!boxSpan(box, o, d, a, b)) continue;
    // Remove [a, b) from every span.
    std::vector<RaySpan> next;
    next.reserve(spans.size() + 1);
    for (const RaySpan& s : spans) {
      if (b <= s.t0 || a >= s.t1) {
        next.push_back(s);
        continue;
      }
      if (s.t0 < a) next.push_back({s.t0, a});
      if (b < s.t1) next.push_back({b, s.t1});
    }
    spans.swap(next);
  }
}

bool ClipRegion::removesAll(const Bounds3f& box, int* culprit) const {
  // The box as six half-spaces, then the planes one by one: the first plane
  // after which no vertex with interior slack remains is the culprit.
  std::vector<HalfSpace> hs = {{{1, 0, 0}, box.lo.x},   {{-1, 0, 0}, -box.hi.x}, {{0, 1, 0}, box.lo.y},
                               {{0, -1, 0}, -box.hi.y}, {{0, 0, 1}, box.lo.z},   {{0, 0, -1}, -box.hi.z}};
  const double slack = 1e-3 * std::max(1.0f, length(box.extent()));  // thinner than this counts as removed
  for (size_t i = 0; i < planes_.size(); ++i) {
    hs.push_back(planes_[i]);
    if (polytopeVertices(hs, slack).empty()) {
      if (culprit) *culprit = int(i);
      return true;
    }
  }
  // What the planes keep is convex: a cut-away removes all of it when it holds every vertex.
  const std::vector<Vec3f> kept = polytopeVertices(hs, 0);
  for (size_t j = 0; j < cutAways_.size(); ++j) {
    const Bounds3f& c = cutAways_[j];
    bool all = !kept.empty();
    for (const Vec3f& p : kept)
      all = all && p.x >= c.lo.x && p.y >= c.lo.y && p.z >= c.lo.z && p.x <= c.hi.x && p.y <= c.hi.y && p.z <= c.hi.z;
    if (all) {
      if (culprit) *culprit = int(planes_.size() + j);
      return true;
    }
  }
  return false;
}

std::string ClipRegion::toString() const {
  std::string s = "ClipRegion{";
  for (const HalfSpace& h : planes_) s += " plane n=" + h.normal.toString() + " >= " + std::to_string(h.offset);
  for (const Bounds3f& b : cutAways_) s += " cut-away " + b.toString();
  return s + " }";
}

}  // namespace farm
