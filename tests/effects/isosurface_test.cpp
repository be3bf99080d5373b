// Isosurfaces by OpenVDB's volume-to-mesh: a sphere of a known field lies on
// the analytic sphere; renderers that each hold their box plus the ghost
// layer see exactly the surface one renderer of the whole volume sees; the
// surfaces of a scene are built once per time step.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "farm/isosurface/isosurface.h"
#include "farm/isosurface/scene_surfaces.h"
#include "farm/scene/scene_coordinates.h"

using namespace farm;

namespace {

// 20 - distance from the world origin: a sphere of world radius 20 - iso.
std::shared_ptr<BrickVolume> ball(Vec3i dims, Vec3f spacing, Bounds3i loaded) {
  VolumeInfo info;
  info.name = "ball";
  info.dims = dims;
  info.spacing = spacing;
  info.valueMin = -20;
  info.valueMax = 20;
  info.background = -1000;  // never the value of a voxel: every brick is stored
  auto v = std::make_shared<BrickVolume>(info, loaded);
  const IndexToWorld w = IndexToWorld::of(info);
  v->fill([&](int i, int j, int k) { return 20.0f - length(w.point(toFloat(Vec3i{i, j, k}))); });
  v->finalize();
  return v;
}

std::shared_ptr<BrickVolume> ballWhole(Vec3i dims, Vec3f spacing) { return ball(dims, spacing, {{0, 0, 0}, dims}); }

}  // namespace

TEST(Isosurface, SphereLiesOnTheAnalyticSphereAndIsClosed) {
  for (const Vec3f spacing : {Vec3f{1, 1, 1}, Vec3f{1, 1.5f, 2}}) {
    const Vec3i dims{int(44 / spacing.x), int(44 / spacing.y), int(44 / spacing.z)};
    const auto v = ballWhole(dims, spacing);
    const std::vector<TriangleMesh> m = extractIsosurfaces(*v, {5.0f});  // radius 15
    ASSERT_EQ(m.size(), 1u);
    const TriangleMesh& s = m[0];
    ASSERT_GT(s.triangles.size(), 1000u);
    EXPECT_EQ(s.problem(), "");
    double worst = 0, worstNormal = 1, area = 0;
    for (size_t i = 0; i < s.positions.size(); ++i) {
      const Vec3f p = s.positions[i];
      worst = std::max(worst, std::fabs(double(length(p)) - 15.0));
      worstNormal = std::min(worstNormal, std::fabs(double(dot(s.normals[i], normalize(p)))));
    }
    for (const auto& t : s.triangles)
      area += 0.5 * length(cross(s.positions[t[1]] - s.positions[t[0]], s.positions[t[2]] - s.positions[t[0]]));
    // Within a small fraction of the finest voxel of the analytic surface; normals radial.
    EXPECT_LT(worst, 0.06 * minComponent(spacing) + 0.02) << "spacing " << spacing.toString();
    EXPECT_GT(worstNormal, 0.99);
    EXPECT_NEAR(area, 4 * kPi * 15 * 15, 0.02 * 4 * kPi * 15 * 15);
    // Closed: every edge belongs to exactly two triangles.
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (const auto& t : s.triangles)
      for (int e = 0; e < 3; ++e) {
        const uint32_t a = t[size_t(e)], b = t[size_t((e + 1) % 3)];
        ++edges[{std::min(a, b), std::max(a, b)}];
      }
    int open = 0;
    for (const auto& [e, n] : edges) open += n != 2;
    EXPECT_EQ(open, 0);
  }
}

TEST(Isosurface, OpenAtTheVolumesFacesLikeParaView) {
  // Radius 25 in a box of half-width 21.5: the sphere leaves the volume, and no cap closes it.
  const auto v = ballWhole({44, 44, 44}, {1, 1, 1});
  const TriangleMesh s = extractIsosurfaces(*v, {-5.0f})[0];
  ASSERT_FALSE(s.empty());
  const IndexToWorld w = IndexToWorld::of(v->info());
  const Bounds3f world{w.point({0, 0, 0}), w.point({43, 43, 43})};  // the last trusted cells end at the voxel centres
  for (const Vec3f& p : s.positions)
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(p[a], world.lo[a]);
      EXPECT_LE(p[a], world.hi[a]);
    }
  for (const Vec3f& p : s.positions) EXPECT_NEAR(length(p), 25.0f, 0.1f);
}

TEST(Isosurface, ValuesOutsideTheDataGiveAnEmptyMesh) {
  const auto v = ballWhole({24, 24, 24}, {1, 1, 1});
  const std::vector<TriangleMesh> m = extractIsosurfaces(*v, {50.0f, -500.0f});
  EXPECT_TRUE(m[0].empty());
  EXPECT_TRUE(m[1].empty());
}

namespace {

// Hits of random rays: two renderers (each its box + `ghost` voxels of the
// volume, its own isosurface, its own half of every ray) against one.
int mismatchesOfSplitRenderers(int ghost, int axis) {
  const Vec3i dims{48, 40, 40};
  const Vec3f spacing{1, 1, 1};
  Bounds3i lo{{0, 0, 0}, dims}, hi{{0, 0, 0}, dims};
  const int cut = 24;  // a brick face
  lo.hi[axis] = std::min(dims[axis], cut + ghost);
  hi.lo[axis] = std::max(0, cut - ghost);
  const auto whole = ballWhole(dims, spacing);
  const auto a = ball(dims, spacing, lo), b = ball(dims, spacing, hi);
  const float iso = 4.3f;
  auto scene = [&](const BrickVolume& v) {
    std::vector<Surface> s;
    s.push_back({std::make_shared<TriangleMesh>(extractIsosurfaces(v, {iso})[0]), nullptr, {1, 1, 1}, 0.5f, true, "iso"});
    return std::make_unique<SurfaceScene>(std::move(s), SurfaceSceneOptions{});
  };
  const auto sw = scene(*whole), sa = scene(*a), sb = scene(*b);
  const IndexToWorld w = IndexToWorld::of(whole->info());
  const float cutWorld = w.point({float(cut), float(cut), float(cut)})[axis];
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  MarchCounters st;
  std::vector<SurfaceHit> all, front, back;
  int mismatches = 0, hits = 0;
  for (int r = 0; r < 3000; ++r) {
    const Vec3f d = normalize(Vec3f{u(rng), u(rng), u(rng)});
    if (std::fabs(d[axis]) < 0.05f) continue;
    // Aim near the cut plane, where the two renderers' surfaces meet.
    Vec3f target{u(rng) * 14, u(rng) * 14, u(rng) * 14};
    target[axis] = cutWorld + u(rng) * 2;
    const Ray ray{target - d * 80.0f, d};
    const float tc = (cutWorld - ray.origin[axis]) / d[axis];
    const SurfaceScene& first = d[axis] > 0 ? *sa : *sb;
    const SurfaceScene& second = d[axis] > 0 ? *sb : *sa;
    sw->intersect(ray, 0, 200, all, st);
    first.intersect(ray, 0, tc, front, st);
    second.intersect(ray, tc, 200, back, st);
    front.insert(front.end(), back.begin(), back.end());
    hits += int(all.size());
    bool same = front.size() == all.size();
    for (size_t i = 0; same && i < all.size(); ++i)
      same = front[i].t == all[i].t && front[i].normal.x == all[i].normal.x && front[i].normal.y == all[i].normal.y;
    mismatches += !same;
  }
  EXPECT_GT(hits, 2000);
  return mismatches;
}

}  // namespace

TEST(Isosurface, RenderersWithTheGhostLayerSeeExactlyTheWholeSurface) {
  for (int axis = 0; axis < 3; ++axis) EXPECT_EQ(mismatchesOfSplitRenderers(kIsosurfaceGhostVoxels, axis), 0) << "axis " << axis;
}

TEST(Isosurface, AThinnerGhostLayerIsNotEnough) {
  // Why kIsosurfaceGhostVoxels is 3: with one voxel, the triangles beside the cut differ.
  EXPECT_GT(mismatchesOfSplitRenderers(1, 0), 0);
}

TEST(SceneSurfaces, BuiltOncePerStepAndOncePerJobWithoutIsosurfaces) {
  const auto v0 = ballWhole({24, 24, 24}, {1, 1, 1});
  SceneSpec spec;
  spec.isosurfaces.push_back({5, false, {1, 0, 0}, 1, 3});
  spec.outline = OutlineSpec{};
  SceneSurfaces surfaces(spec, v0->info());
  ASSERT_TRUE(surfaces.declared());
  ASSERT_TRUE(surfaces.perStep());
  const auto s0 = surfaces.forStep(0, *v0);
  ASSERT_TRUE(s0);
  EXPECT_EQ(s0->surfaces().size(), 2u);  // the outline, then the isosurface
  EXPECT_EQ(surfaces.forStep(0, *v0), s0);
  EXPECT_EQ(surfaces.scenesBuilt(), 1);
  surfaces.forStep(1, *v0);
  surfaces.forStep(0, *v0);
  EXPECT_EQ(surfaces.scenesBuilt(), 2);  // the last two steps asked for stay
  surfaces.forStep(2, *v0);              // drops step 1, the one asked for least recently
  surfaces.forStep(0, *v0);
  EXPECT_EQ(surfaces.scenesBuilt(), 3);
  surfaces.forStep(1, *v0);
  EXPECT_EQ(surfaces.scenesBuilt(), 4);

  SceneSpec fixedOnly;
  fixedOnly.outline = OutlineSpec{};
  SceneSurfaces fixed(fixedOnly, v0->info());
  EXPECT_FALSE(fixed.perStep());
  EXPECT_EQ(fixed.forStep(0, *v0), fixed.forStep(7, *v0));
  EXPECT_EQ(fixed.scenesBuilt(), 1);

  SceneSurfaces none(SceneSpec{}, v0->info());
  EXPECT_FALSE(none.declared());
  EXPECT_EQ(none.forStep(0, *v0), nullptr);
  EXPECT_EQ(none.scenesBuilt(), 0);
}

TEST(SceneSurfaces, MeshesArePlacedInTheCoordinatesTheJobNames) {
  const auto v = ballWhole({33, 17, 9}, {1, 2, 4});
  const IndexToWorld w = IndexToWorld::of(v->info());
  const Bounds3f world{w.point({0, 0, 0}), w.point({32, 16, 8})};  // the voxels' centres
  for (const SceneCoordinates c : {SceneCoordinates::Unit, SceneCoordinates::Index, SceneCoordinates::World}) {
    SceneSpec spec;
    spec.meshes.push_back({"cube.obj", std::string(VOLFARM_TEST_DATA) + "/meshes/cube.obj", {1, 1, 1}, 1, c, 4});
    SceneSurfaces s(spec, v->info());
    const Bounds3f b = s.forStep(0, *v)->surfaces()[0].mesh->bounds();
    const Bounds3f expected = c == SceneCoordinates::Unit    ? world  // the unit cube spans the voxel centres
                              : c == SceneCoordinates::World ? Bounds3f{{0, 0, 0}, {1, 1, 1}}
                                                             : Bounds3f{world.lo, world.lo + Vec3f{1, 2, 4}};  // one voxel
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(b.lo[a], expected.lo[a], 1e-5f) << toString(c);
      EXPECT_NEAR(b.hi[a], expected.hi[a], 1e-5f) << toString(c);
    }
  }
}

TEST(SceneSurfaces, IsovaluesAndOutlineRadius) {
  VolumeInfo info;
  info.dims = {1001, 1001, 1001};
  info.valueMin = 10;
  info.valueMax = 30;
  EXPECT_FLOAT_EQ(isoValueOf({0.25, true, {}, 1, 0}, info), 15.0f);
  EXPECT_FLOAT_EQ(isoValueOf({12, false, {}, 1, 0}, info), 12.0f);
  OutlineSpec o;
  EXPECT_NEAR(outlineRadius(o, info), 0.002f * length(info.worldBounds().extent()), 1e-5f);  // 0.2 % of the diagonal
  EXPECT_GT(outlineRadius(o, info), 3.4f);
  info.dims = {101, 101, 101};
  EXPECT_FLOAT_EQ(outlineRadius(o, info), 0.5f);  // at least half a voxel
  o.radius = 2;
  EXPECT_FLOAT_EQ(outlineRadius(o, info), 2.0f);
}
