// Clip planes and cut-aways: points, ray spans that agree with the points,
// spans independent of the segment asked for, and "removes everything".
#include <gtest/gtest.h>

#include <random>

#include "farm/job/scene_spec.h"
#include "farm/scene/clip_region.h"
#include "farm/scene/scene_coordinates.h"

using namespace farm;

namespace {
bool inSpans(const std::vector<RaySpan>& s, float t) {
  for (const RaySpan& r : s)
    if (t >= r.t0 && t < r.t1) return true;
  return false;
}
}  // namespace

TEST(ClipRegion, PlanesKeepTheSideTheirNormalPointsInto) {
  const ClipRegion c({{{2, 0, 0}, 20}}, {});  // x >= 10 (normal made unit)
  EXPECT_TRUE(c.keeps({10, 0, 0}));
  EXPECT_TRUE(c.keeps({11, -5, 3}));
  EXPECT_FALSE(c.keeps({9.99f, 0, 0}));
  EXPECT_FLOAT_EQ(c.planes()[0].offset, 10);
}

TEST(ClipRegion, CutAwayRemovesItsInside) {
  const ClipRegion c({}, {{{0, 0, 0}, {4, 4, 4}}});
  EXPECT_FALSE(c.keeps({1, 1, 1}));
  EXPECT_TRUE(c.keeps({5, 1, 1}));
  EXPECT_TRUE(c.keeps({4, 1, 1}));  // half-open
}

TEST(ClipRegion, SpansAgreeWithPointsAndDoNotDependOnTheSegment) {
  const ClipRegion c({{{1, 0.2f, 0}, 3}, {{0, -1, 0.3f}, -20}}, {{{5, 5, 5}, {12, 14, 11}}, {{-3, 8, 0}, {2, 12, 6}}});
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<RaySpan> spans, part;
  int agree = 0, total = 0;
  for (int r = 0; r < 300; ++r) {
    const Vec3f o{u(rng) * 30, u(rng) * 30, u(rng) * 30};
    const Vec3f d = normalize(Vec3f{u(rng), u(rng), u(rng)});
    c.keptSpans(o, d, 0, 80, spans);
    for (size_t i = 1; i < spans.size(); ++i) EXPECT_LE(spans[i - 1].t1, spans[i].t0);
    for (float t = 0.05f; t < 80; t += 0.37f) {
      ++total;
      agree += inSpans(spans, t) == c.keeps(o + d * t);
    }
    // A sub-segment sees the same span ends inside it.
    c.keptSpans(o, d, 20, 50, part);
    for (const RaySpan& s : part) {
      EXPECT_GE(s.t0, 20);
      EXPECT_LE(s.t1, 50);
      bool found = false;
      for (const RaySpan& w : spans) found = found || (w.t0 <= s.t0 && s.t1 <= w.t1 && (s.t0 == 20 || s.t0 == w.t0) && (s.t1 == 50 || s.t1 == w.t1));
      EXPECT_TRUE(found);
    }
  }
  // Points within rounding of a span end may disagree; nothing else.
  EXPECT_GE(agree, total - 10);
}

TEST(ClipRegion, RemovesAllNamesTheCulprit) {
  const Bounds3f box{{0, 0, 0}, {63, 63, 63}};
  int culprit = -1;
  EXPECT_FALSE(ClipRegion({{{1, 0, 0}, 10}}, {}).removesAll(box));
  // Keeps x >= 70: nothing of the box.
  EXPECT_TRUE(ClipRegion({{{1, 0, 0}, 10}, {{1, 0, 0}, 70}}, {}).removesAll(box, &culprit));
  EXPECT_EQ(culprit, 1);
  // Keeps x >= 40 and x <= 30 together: nothing; the second plane is to blame.
  EXPECT_TRUE(ClipRegion({{{1, 0, 0}, 40}, {{-1, 0, 0}, -30}}, {}).removesAll(box, &culprit));
  EXPECT_EQ(culprit, 1);
  // A plane exactly on a face, keeping the outside: a sheet of no thickness is nothing.
  EXPECT_TRUE(ClipRegion({{{-1, 0, 0}, 0}}, {}).removesAll(box, &culprit));
  EXPECT_EQ(culprit, 0);
  // A cut-away covering what the plane leaves.
  EXPECT_TRUE(ClipRegion({{{1, 0, 0}, 50}}, {{{49, -1, -1}, {64, 64, 64}}}).removesAll(box, &culprit));
  EXPECT_EQ(culprit, 1);
  EXPECT_FALSE(ClipRegion({{{1, 0, 0}, 50}}, {{{51, -1, -1}, {64, 64, 64}}}).removesAll(box));
  EXPECT_TRUE(ClipRegion({}, {{{-1, -1, -1}, {64, 64, 64}}}).removesAll(box, &culprit));
  EXPECT_EQ(culprit, 0);
  // An oblique plane through a corner only.
  EXPECT_FALSE(ClipRegion({{normalize(Vec3f{1, 1, 1}), 62 * 1.7320508f}}, {}).removesAll(box));
  EXPECT_TRUE(ClipRegion({{normalize(Vec3f{1, 1, 1}), 64 * 1.7320508f}}, {}).removesAll(box));
}

TEST(SceneCoordinates, IndexWorldAndUnitNameTheSamePoints) {
  VolumeInfo info;
  info.dims = {65, 33, 17};
  info.spacing = {1, 2, 4};
  const Vec3f corner = toIndexPoint({1, 1, 1}, SceneCoordinates::Unit, info);
  EXPECT_EQ(corner.x, 64);
  EXPECT_EQ(corner.y, 32);
  EXPECT_EQ(corner.z, 16);
  const Vec3f centre = toIndexPoint({0, 0, 0}, SceneCoordinates::World, info);
  EXPECT_FLOAT_EQ(centre.x, 32);
  EXPECT_FLOAT_EQ(centre.y, 16);
  EXPECT_FLOAT_EQ(centre.z, 8);
  // A world plane x + y = 0 through the centre: in index space its normal bends with the spacing.
  SceneSpec s;
  s.clipPlanes.push_back({{0, 0, 0}, {1, 1, 0}, SceneCoordinates::World, 1});
  const ClipRegion c = ClipRegion::fromScene(s, info);
  const IndexToWorld w = IndexToWorld::of(info);
  for (Vec3f p : {Vec3f{40, 16, 3}, Vec3f{20, 20, 3}, Vec3f{32, 12, 9}, Vec3f{30, 17.5f, 0}}) {
    const Vec3f pw = w.point(p);
    EXPECT_EQ(c.keeps(p), pw.x + pw.y >= -1e-4f) << p.toString();
  }
}
