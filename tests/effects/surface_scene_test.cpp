// The Embree query the ray caster composites with: hits in order, segment-
// exact (adjacent half-open segments share every hit exactly once), the
// first opaque hit ends the list, clipping by the volume's spans, and the
// counters that prove a scene without surfaces makes no Embree call.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "farm/surfaces/surface_scene.h"

using namespace farm;

namespace {

// A UV sphere with exact outward normals.
std::shared_ptr<TriangleMesh> sphere(Vec3f c, float r, int rings = 24, int sectors = 48) {
  auto m = std::make_shared<TriangleMesh>();
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      const float th = kPi * float(i) / float(rings), ph = 2 * kPi * float(j) / float(sectors);
      const Vec3f n{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
      m->positions.push_back(c + n * r);
      m->normals.push_back(n);
    }
  auto id = [&](int i, int j) { return uint32_t(i * sectors + (j % sectors)); };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      m->triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m->triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

std::vector<Surface> translucentScene() {
  std::vector<Surface> s;
  s.push_back({sphere({0, 0, 0}, 10), nullptr, {1, 0, 0}, 0.4f, true, "big"});
  s.push_back({sphere({3, 1, -2}, 4), nullptr, {0, 1, 0}, 0.3f, true, "small"});
  auto tubes = std::make_shared<TubeSet>(boxOutline({{-12, -12, -12}, {12, 12, 12}}, 0.5f));
  s.push_back({nullptr, tubes, {1, 1, 1}, 0.5f, false, "outline"});
  return s;
}

Ray rayFrom(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1, 1);
  Vec3f d;
  do d = {u(rng), u(rng), u(rng)};
  while (length(d) < 0.2f);
  d = normalize(d);
  const Vec3f target{u(rng) * 11, u(rng) * 11, u(rng) * 11};
  return {target - d * 60.0f, d};
}

bool sameHit(const SurfaceHit& a, const SurfaceHit& b) {
  return a.t == b.t && a.surface == b.surface && a.normal.x == b.normal.x && a.normal.y == b.normal.y &&
         a.normal.z == b.normal.z && a.opacity == b.opacity;
}

}  // namespace

TEST(SurfaceScene, HitsComeFrontToBackWithTheirSurfaceNormalAndColour) {
  SurfaceScene scene(translucentScene(), {});
  EXPECT_GT(scene.primitives(), 4000u);
  EXPECT_GT(scene.memoryBytes(), 0u);
  MarchCounters st;
  std::vector<SurfaceHit> hits;
  // Along +x through the centre: outline? no (inside the box's faces); big sphere twice, small sphere twice.
  scene.intersect({{-60, 0.5f, 0.25f}, {1, 0, 0}}, 0, 1000, hits, st);
  ASSERT_GE(hits.size(), 2u);
  for (size_t i = 1; i < hits.size(); ++i) EXPECT_LE(hits[i - 1].t, hits[i].t);
  EXPECT_EQ(hits.front().surface, 0u);
  EXPECT_NEAR(hits.front().t, 60 - std::sqrt(100 - 0.25f * 0.25f - 0.5f * 0.5f), 0.1f);
  EXPECT_NEAR(hits.front().normal.x, -1, 0.02f);  // the sphere's normal there
  EXPECT_EQ(hits.front().color.r, 1.0f);
  EXPECT_FLOAT_EQ(hits.front().opacity, 0.4f);
  EXPECT_EQ(st.surfaceCalls, 1u);
  EXPECT_EQ(st.surfaceHits, hits.size());
}

TEST(SurfaceScene, TubesAreHitAtTheirRadius) {
  std::vector<Surface> s;
  s.push_back({nullptr, std::make_shared<TubeSet>(boxOutline({{-5, -5, -5}, {5, 5, 5}}, 0.25f)), {1, 1, 1}, 1, false, "outline"});
  SurfaceScene scene(std::move(s), {});
  MarchCounters st;
  std::vector<SurfaceHit> hits;
  // Straight at the edge x = -5, y = -5, running along z, from the -x side.
  scene.intersect({{-50, -5, 0}, {1, 0, 0}}, 0, 100, hits, st);
  ASSERT_EQ(hits.size(), 1u);  // opaque: the first hit ends the list
  EXPECT_NEAR(hits[0].t, 45 - 0.25f, 1e-3f);
  EXPECT_NEAR(std::fabs(hits[0].normal.x), 1, 1e-3f);
}

TEST(SurfaceScene, AdjacentSegmentsReportEveryHitExactlyOnce) {
  SurfaceScene scene(translucentScene(), {});
  std::mt19937 rng(7);
  MarchCounters st;
  std::vector<SurfaceHit> whole, part;
  int hitsChecked = 0, splitsOnAHit = 0;
  for (int r = 0; r < 2000; ++r) {
    const Ray ray = rayFrom(rng);
    scene.intersect(ray, 0, 200, whole, st);
    // Split points: random ones and the exact t of hits (where the half-open rule decides),
    // and the floats just beside them.
    std::vector<float> cuts;
    std::uniform_real_distribution<float> u(0, 200);
    for (int k = 0; k < 3; ++k) cuts.push_back(u(rng));
    for (const SurfaceHit& h : whole) {
      cuts.push_back(h.t);
      cuts.push_back(std::nextafter(h.t, 0.0f));
      cuts.push_back(std::nextafter(h.t, 1000.0f));
      ++splitsOnAHit;
    }
    std::sort(cuts.begin(), cuts.end());
    cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
    std::vector<SurfaceHit> joined;
    float t0 = 0;
    cuts.push_back(200);
    for (float t1 : cuts) {
      scene.intersect(ray, t0, t1, part, st);
      for (const SurfaceHit& h : part) {
        EXPECT_GE(h.t, t0);
        EXPECT_LT(h.t, t1);
      }
      joined.insert(joined.end(), part.begin(), part.end());
      t0 = t1;
    }
    ASSERT_EQ(joined.size(), whole.size()) << "ray " << r;
    for (size_t i = 0; i < whole.size(); ++i) EXPECT_TRUE(sameHit(joined[i], whole[i])) << "ray " << r << " hit " << i;
    hitsChecked += int(whole.size());
  }
  EXPECT_GT(hitsChecked, 2500);
  EXPECT_GT(splitsOnAHit, 2500);
}

TEST(SurfaceScene, ScenesCulledToEachSideOfAPlaneTogetherEqualTheWhole) {
  // Two renderers: one owns x < 0.3, the other x >= 0.3; each builds only what meets its half.
  const float cut = 0.3f;
  SurfaceSceneOptions left, right;
  left.cull = Bounds3f{{-100, -100, -100}, {cut, 100, 100}};
  right.cull = Bounds3f{{cut, -100, -100}, {100, 100, 100}};
  SurfaceScene whole(translucentScene(), {}), a(translucentScene(), left), b(translucentScene(), right);
  EXPECT_LT(a.primitives(), whole.primitives());
  EXPECT_LT(b.primitives(), whole.primitives());
  std::mt19937 rng(11);
  MarchCounters st;
  std::vector<SurfaceHit> all, front, back;
  int compared = 0;
  for (int r = 0; r < 400; ++r) {
    const Ray ray = rayFrom(rng);
    if (ray.direction.x == 0) continue;
    // The t where the ray crosses the plane: both renderers compute it alike.
    const float tc = std::clamp((cut - ray.origin.x) / ray.direction.x, 0.0f, 200.0f);
    const SurfaceScene& first = ray.direction.x > 0 ? a : b;
    const SurfaceScene& second = ray.direction.x > 0 ? b : a;
    whole.intersect(ray, 0, 200, all, st);
    first.intersect(ray, 0, tc, front, st);
    second.intersect(ray, tc, 200, back, st);
    front.insert(front.end(), back.begin(), back.end());
    ASSERT_EQ(front.size(), all.size()) << "ray " << r;
    for (size_t i = 0; i < all.size(); ++i) EXPECT_TRUE(sameHit(front[i], all[i]));
    compared += int(all.size());
  }
  EXPECT_GT(compared, 500);
}

TEST(SurfaceScene, TheFirstOpaqueHitEndsTheListAndHidesWhatIsBehind) {
  std::vector<Surface> s = translucentScene();
  s[1].opacity = 1;  // the small sphere, inside the big one
  SurfaceScene scene(std::move(s), {});
  MarchCounters st;
  std::vector<SurfaceHit> hits;
  scene.intersect({{-60, 1, -2}, {1, 0, 0}}, 0, 200, hits, st);
  ASSERT_EQ(hits.size(), 2u);  // into the big sphere, onto the small one; nothing behind
  EXPECT_EQ(hits[0].surface, 0u);
  EXPECT_EQ(hits[1].surface, 1u);
  EXPECT_FLOAT_EQ(hits[1].opacity, 1);
  EXPECT_NEAR(hits[1].t, 60 + 3 - 4, 0.05f);
  // A segment that starts behind the opaque hit still sees what is there: segments are independent.
  scene.intersect({{-60, 1, -2}, {1, 0, 0}}, 62, 200, hits, st);
  EXPECT_FALSE(hits.empty());
}

TEST(SurfaceScene, ClipSpansRemoveHitsOfClippedSurfacesOnly) {
  // Index space = world space here (spacing 1, origin 0); keep x >= 0.
  SurfaceSceneOptions opt;
  opt.clip = ClipRegion({{{1, 0, 0}, 0}}, {});
  opt.frame = {{0, 0, 0}, {1, 1, 1}};
  SurfaceScene clipped(translucentScene(), opt), plain(translucentScene(), {});
  MarchCounters st;
  std::vector<SurfaceHit> a, b;
  const Ray ray{{-60, 0.5f, 0.25f}, {1, 0, 0}};
  plain.intersect(ray, 0, 200, a, st);
  clipped.intersect(ray, 0, 200, b, st);
  size_t kept = 0;
  for (const SurfaceHit& h : a) {
    const float x = ray.origin.x + h.t;
    if (x >= 0 || h.surface == 2) ++kept;  // the outline is not clipped
  }
  EXPECT_EQ(b.size(), kept);
  for (const SurfaceHit& h : b) EXPECT_TRUE(ray.origin.x + h.t >= 0 || h.surface == 2);
  EXPECT_LT(b.size(), a.size());
}

TEST(SurfaceScene, NoSurfacesNoEmbreeCall) {
  SurfaceScene scene({}, {});
  EXPECT_TRUE(scene.empty());
  MarchCounters st;
  std::vector<SurfaceHit> hits;
  scene.intersect({{0, 0, -10}, {0, 0, 1}}, 0, 100, hits, st);
  EXPECT_TRUE(hits.empty());
  EXPECT_EQ(st.surfaceCalls, 0u);
  EXPECT_EQ(st.surfaceHits, 0u);
  // Everything culled away is empty too.
  SurfaceSceneOptions far;
  far.cull = Bounds3f{{100, 100, 100}, {101, 101, 101}};
  EXPECT_TRUE(SurfaceScene(translucentScene(), far).empty());
}

// Embree's packet query (rtcIntersect16) returns what one query per ray does,
// hit for hit: random rays and segments, a clipped scene with an opaque
// surface, packets of every size, rays with empty segments left out.
TEST(SurfaceScene, PacketQueriesEqualOneQueryPerRay) {
  SurfaceSceneOptions opt;
  opt.clip = ClipRegion({{{1, 0.2f, 0}, 0.5f}}, {});
  opt.frame = {{0, 0, 0}, {1, 1, 1}};
  std::vector<Surface> s = translucentScene();
  s[1].opacity = 1;
  SurfaceScene scene(std::move(s), opt);
  std::mt19937 rng(24);
  std::uniform_real_distribution<float> u(0, 1);
  constexpr int K = SurfaceScene::kPacket;
  int compared = 0, packets = 0;
  for (int round = 0; round < 200; ++round) {
    const int n = 1 + round % K;
    Ray rays[K];
    float t0[K], t1[K];
    for (int r = 0; r < n; ++r) {
      rays[r] = rayFrom(rng);
      t0[r] = u(rng) < 0.3f ? 0 : 30 + 40 * u(rng);
      t1[r] = u(rng) < 0.1f ? t0[r] : t0[r] + 100 * u(rng);  // some empty segments
    }
    MarchCounters single, packed;
    std::vector<SurfaceHit> one, many[K];
    scene.intersectPacket(rays, t0, t1, n, many, packed);
    for (int r = 0; r < n; ++r) {
      scene.intersect(rays[r], t0[r], t1[r], one, single);
      ASSERT_EQ(many[r].size(), one.size()) << "round " << round << " ray " << r;
      for (size_t i = 0; i < one.size(); ++i) EXPECT_TRUE(sameHit(many[r][i], one[i])) << "round " << round << " ray " << r;
      compared += int(one.size());
    }
    EXPECT_EQ(packed.surfaceCalls, single.surfaceCalls);
    EXPECT_EQ(packed.surfaceHits, single.surfaceHits);
    ++packets;
  }
  EXPECT_GT(compared, 500);
}

// The scene keeps its surfaces' box from the build (the ray caster cuts each
// ray's query to it every frame): every mesh position and tube, the radius
// included, within a hair; the same box when the build is culled (the box
// is of the surfaces, not of the primitives one renderer built); and a ray
// that misses the box has no hit.
TEST(SurfaceScene, KeepsTheBoxOfItsSurfaces) {
  const SurfaceScene scene(translucentScene(), {});
  const Bounds3f b = scene.bounds();
  // The outline's tubes along the edges of [-12, 12]^3, radius 0.5, enclose both spheres.
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(b.lo[a], -12.5f) << a;
    EXPECT_GE(b.lo[a], -12.5f - 1e-2f) << a;
    EXPECT_GE(b.hi[a], 12.5f) << a;
    EXPECT_LE(b.hi[a], 12.5f + 1e-2f) << a;
  }
  // A mesh alone: its positions' box.
  std::vector<Surface> one;
  one.push_back({sphere({3, 1, -2}, 4), nullptr, {0, 1, 0}, 0.3f, true, "small"});
  const SurfaceScene small(std::move(one), {});
  const Vec3f lo{-1, -3, -6}, hi{7, 5, 2};
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(small.bounds().lo[a], lo[a]) << a;
    EXPECT_GE(small.bounds().lo[a], lo[a] - 1e-2f) << a;
    EXPECT_GE(small.bounds().hi[a], hi[a]) << a;
    EXPECT_LE(small.bounds().hi[a], hi[a] + 1e-2f) << a;
  }
  SurfaceSceneOptions culled;
  culled.cull = Bounds3f{{-20, -20, -20}, {0, 20, 20}};
  const SurfaceScene half(translucentScene(), culled);
  EXPECT_LT(half.primitives(), scene.primitives());
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(half.bounds().lo[a], b.lo[a]);
    EXPECT_EQ(half.bounds().hi[a], b.hi[a]);
  }

  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<SurfaceHit> hits;
  MarchCounters st;
  int missed = 0;
  for (int i = 0; i < 4000; ++i) {
    Vec3f d{u(rng), u(rng), u(rng)};
    if (length(d) < 0.2f) continue;
    d = normalize(d);
    const Vec3f target{u(rng) * 20, u(rng) * 20, u(rng) * 20};
    const Ray ray{target - d * 60.0f, d};
    // The slab test against the box.
    float t0 = 0, t1 = 1e30f;
    for (int a = 0; a < 3; ++a) {
      const float inv = 1 / ray.direction[a];
      float ta = (b.lo[a] - ray.origin[a]) * inv, tb = (b.hi[a] - ray.origin[a]) * inv;
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    }
    if (t0 <= t1) continue;
    ++missed;
    scene.intersect(ray, 0, 1e30f, hits, st);
    EXPECT_TRUE(hits.empty()) << "a ray beside the box hits at t " << hits[0].t;
  }
  EXPECT_GT(missed, 500);
}
