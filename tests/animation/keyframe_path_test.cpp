#include "farm/animation/keyframe_path.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "animation_test_util.h"
#include "farm/animation/keyframe_timeline.h"
#include "farm/render/frame_setup.h"

using namespace farm;
using farm::test::angleBetween;
using farm::test::key;
using farm::test::videoJob;

namespace {

void expectFinite(const FrameParams& f) {
  EXPECT_TRUE(std::isfinite(f.view.azimuth) && std::isfinite(f.view.zenith) && std::isfinite(f.view.zoom) &&
              std::isfinite(f.time));
  EXPECT_GE(f.view.azimuth, 0);
  EXPECT_LT(f.view.azimuth, 360);
  EXPECT_GE(f.view.zenith, 0);
  EXPECT_LE(f.view.zenith, 180);
}

Keyframe withRanges(Keyframe k, Color c, float alpha) {
  k.ranges = {RangeSpec{0, c, alpha}, RangeSpec{1, Color{0.5f, 0.5f, 0.5f}, 0.5f}};
  return k;
}

}  // namespace

TEST(InterpolateFrames, OneKeyframeGivesEveryFrameThatKeyframe) {
  const Keyframe k = withRanges(key(30, 40, 2, 3.5f), Color{1, 0, 0}, 0.25f);
  const auto frames = interpolateFrames(videoJob({k}, 2, 10));
  ASSERT_EQ(frames.size(), 20u);
  for (const FrameParams& f : frames) {
    EXPECT_EQ(f.view.azimuth, 30);
    EXPECT_EQ(f.view.zenith, 40);
    EXPECT_EQ(f.view.zoom, 2);
    EXPECT_EQ(f.time, 3.5f);
    ASSERT_EQ(f.ranges.size(), 2u);
    EXPECT_EQ(f.ranges[0].alpha, 0.25f);
    EXPECT_EQ(f.ranges[0].color.r, 1);
    EXPECT_EQ(f.segment, 0);
  }
}

TEST(InterpolateFrames, TwoIdenticalKeyframesStayPutWithEveryEasing) {
  for (KeyframeEasing easing : {KeyframeEasing::Linear, KeyframeEasing::Smooth, KeyframeEasing::Spline}) {
    Keyframe k = key(200, 70, 1.5f, 2);
    k.easing = easing;
    const auto frames = interpolateFrames(videoJob({k, k}, 1, 25));
    ASSERT_EQ(frames.size(), 25u);
    for (const FrameParams& f : frames) {
      expectFinite(f);
      EXPECT_NEAR(f.view.azimuth, 200, 1e-3);
      EXPECT_NEAR(f.view.zenith, 70, 1e-3);
      EXPECT_NEAR(f.view.zoom, 1.5f, 1e-5);
      EXPECT_NEAR(f.time, 2, 1e-6);
    }
  }
}

TEST(InterpolateFrames, LinearMidpointsOfEveryParameter) {
  Keyframe a = withRanges(key(0, 60, 1, 0), Color{1, 0, 0}, 0);
  Keyframe b = withRanges(key(90, 120, 3, 4), Color{0, 0, 1}, 1);
  const auto frames = interpolateFrames(videoJob({a, b}, 2.1, 10));  // 21 frames, frame 10 is halfway
  ASSERT_EQ(frames.size(), 21u);
  const FrameParams& mid = frames[10];
  EXPECT_NEAR(mid.view.azimuth, 45, 1e-3);
  EXPECT_NEAR(mid.view.zenith, 90, 1e-3);
  EXPECT_NEAR(mid.view.zoom, 2, 1e-5);
  EXPECT_NEAR(mid.time, 2, 1e-5);  // fractional time step
  EXPECT_NEAR(mid.ranges[0].color.r, 0.5f, 1e-5);
  EXPECT_NEAR(mid.ranges[0].color.b, 0.5f, 1e-5);
  EXPECT_NEAR(mid.ranges[0].alpha, 0.5f, 1e-5);
  EXPECT_EQ(frames.front().view.azimuth, 0);
  EXPECT_EQ(frames.back().view.azimuth, 90);  // the last frame shows the last keyframe
  EXPECT_EQ(frames.back().time, 4);
}

TEST(InterpolateFrames, AzimuthTakesTheShorterArcThroughZero) {
  const auto frames = interpolateFrames(videoJob({key(350, 90), key(10, 90)}, 2.1, 10));
  ASSERT_EQ(frames.size(), 21u);
  for (size_t i = 1; i < frames.size(); ++i) {
    expectFinite(frames[i]);
    EXPECT_NEAR(shortestAzimuthDelta(frames[i - 1].view.azimuth, frames[i].view.azimuth), 1.0f, 1e-3);
  }
  EXPECT_NEAR(shortestAzimuthDelta(0, frames[10].view.azimuth), 0, 1e-3);  // through 0/360, not 180
  EXPECT_NEAR(frames.back().view.azimuth, 10, 1e-4);
}

TEST(InterpolateFrames, SmoothEasesInAndOutThroughTheSameMidpoint) {
  Keyframe a = key(0, 90), b = key(100, 90);
  a.easing = KeyframeEasing::Smooth;
  const auto smooth = interpolateFrames(videoJob({a, b}, 2.1, 10));
  const auto linear = interpolateFrames(videoJob({key(0, 90), b}, 2.1, 10));
  EXPECT_NEAR(smooth[10].view.azimuth, 50, 1e-3);
  EXPECT_LT(smooth[1].view.azimuth, 0.5f * linear[1].view.azimuth);  // slow start
  EXPECT_GT(smooth[19].view.azimuth, linear[19].view.azimuth);       // slow end
  EXPECT_NEAR(smooth[1].view.azimuth, 100 * (0.05f * 0.05f * (3 - 2 * 0.05f)), 1e-3);
}

TEST(InterpolateFrames, ZeroLengthSegmentIsSkippedWithoutNaN) {
  Keyframe a = key(0, 90), b = key(90, 90), c = key(180, 90);
  a.transition = 0;  // a and b share the time 0: the animation starts on b
  const auto frames = interpolateFrames(videoJob({a, b, c}, 1.1, 10));
  ASSERT_EQ(frames.size(), 11u);
  EXPECT_EQ(frames[0].segment, 1);
  EXPECT_NEAR(frames[0].view.azimuth, 90, 1e-4);
  EXPECT_NEAR(frames[5].view.azimuth, 135, 1e-3);
  for (const FrameParams& f : frames) expectFinite(f);
}

TEST(InterpolateFrames, NonIntegerFrameCountRoundsHalfUpAndEndsOnTheLastKeyframe) {
  const auto frames = interpolateFrames(videoJob({key(0, 90, 1, 0), key(90, 45, 2, 9)}, 2.5, 25));
  ASSERT_EQ(frames.size(), 63u);  // 62.5
  EXPECT_NEAR(frames.back().view.azimuth, 90, 1e-4);
  EXPECT_NEAR(frames.back().view.zenith, 45, 1e-4);
  EXPECT_EQ(frames.back().time, 9);
}

TEST(InterpolateFrames, HoldShowsTheKeyframeUnchanged) {
  Keyframe a = key(0, 90), b = key(90, 90);
  a.hold = 1;
  const auto frames = interpolateFrames(videoJob({a, b}, 2.1, 10));  // span 2 s: hold 1, move 1
  for (int i = 0; i <= 10; ++i) EXPECT_EQ(frames[i].view.azimuth, 0) << i;
  EXPECT_NEAR(frames[15].view.azimuth, 45, 1e-3);
  EXPECT_EQ(frames[20].view.azimuth, 90);
}

TEST(InterpolateFrames, SplineOverThePoleIsContinuousAndFinite) {
  // Zenith 10 at azimuths 0 and 180: the shortest path crosses the north pole.
  Keyframe a = key(0, 10), b = key(180, 10);
  a.easing = KeyframeEasing::Spline;
  const auto frames = interpolateFrames(videoJob({a, b}, 2.1, 10));
  ASSERT_EQ(frames.size(), 21u);
  float minZenith = 180;
  for (size_t i = 0; i < frames.size(); ++i) {
    expectFinite(frames[i]);
    minZenith = std::min(minZenith, frames[i].view.zenith);
    if (i > 0) {  // 20 degrees in 20 steps
      EXPECT_NEAR(angleBetween(frames[i - 1].view, frames[i].view), 1.0f, 0.05f) << i;
    }
  }
  EXPECT_LT(minZenith, 0.01f);  // it does go over the top, not round the pole
  EXPECT_NEAR(frames.back().view.azimuth, 180, 1e-3);
}

TEST(InterpolateFrames, OppositeKeyframesStayFiniteWithEveryEasing) {
  // Zenith 10 -> 170 at azimuths 0 -> 180: antipodal, no shortest path.
  for (KeyframeEasing easing : {KeyframeEasing::Linear, KeyframeEasing::Smooth, KeyframeEasing::Spline}) {
    Keyframe a = key(0, 10), b = key(180, 170);
    a.easing = easing;
    const auto frames = interpolateFrames(videoJob({a, b}, 2.1, 10));
    for (size_t i = 0; i < frames.size(); ++i) {
      expectFinite(frames[i]);
      // Continuous: 160 degrees or more in 20 steps, never one big jump.
      if (i > 0) {
        EXPECT_LT(angleBetween(frames[i - 1].view, frames[i].view), 30.0f) << i;
      }
    }
    EXPECT_NEAR(frames.back().view.zenith, 170, 1e-3);
  }
}

TEST(InterpolateFrames, SplinePassesThroughEveryKeyframeAtConstantSpeed) {
  std::vector<Keyframe> keys{key(0, 90), key(60, 60), key(120, 90)};
  for (Keyframe& k : keys) k.easing = KeyframeEasing::Spline;
  const auto frames = interpolateFrames(videoJob({keys}, 4.1, 10));  // 41 frames, keyframe 1 at frame 20
  ASSERT_EQ(frames.size(), 41u);
  EXPECT_NEAR(frames[20].view.azimuth, 60, 1e-3);
  EXPECT_NEAR(frames[20].view.zenith, 60, 1e-3);
  float lo = 1e9f, hi = 0;
  for (int i = 1; i <= 20; ++i) {
    const float step = angleBetween(frames[i - 1].view, frames[i].view);
    lo = std::min(lo, step);
    hi = std::max(hi, step);
  }
  EXPECT_LT(hi / lo, 1.01f);  // constant speed within the segment
}

TEST(InterpolateFrames, LinearPathThroughAKeyframeOnThePoleIsFiniteAndReachesIt) {
  // Zenith 0 exactly: azimuth means nothing there, yet every frame must be a valid view.
  for (KeyframeEasing easing : {KeyframeEasing::Linear, KeyframeEasing::Smooth}) {
    Keyframe a = key(0, 40), pole = key(200, 0), c = key(20, 40);
    a.easing = pole.easing = easing;
    const auto frames = interpolateFrames(videoJob({a, pole, c}, 2.1, 10));  // the pole at frame 10
    ASSERT_EQ(frames.size(), 21u);
    for (const FrameParams& f : frames) expectFinite(f);
    EXPECT_NEAR(frames[10].view.zenith, 0, 1e-4);
    EXPECT_NEAR(frames.back().view.zenith, 40, 1e-4);
  }
}

namespace {

using farm::test::cameraTurn;
using farm::test::spline;

// The camera's whole turn from each frame to the next, degrees.
std::vector<float> turns(const std::vector<FrameParams>& frames) {
  std::vector<float> t;
  for (size_t i = 1; i < frames.size(); ++i) t.push_back(cameraTurn(frames[i - 1].view, frames[i].view));
  return t;
}

// No turn is more than 1.5 times the mean of its two neighbours, or above `most`.
::testing::AssertionResult turnsEvenly(const std::vector<float>& t, float most) {
  for (size_t i = 0; i < t.size(); ++i) {
    if (!(t[i] <= most)) return ::testing::AssertionFailure() << "turn " << t[i] << " at frame " << i;
    if (i == 0 || i + 1 == t.size()) continue;
    const float neighbours = 0.5f * (t[i - 1] + t[i + 1]);
    if (t[i] > 1.5f * neighbours)
      return ::testing::AssertionFailure() << "turn " << t[i] << " at frame " << i << ", neighbours " << t[i - 1]
                                           << " and " << t[i + 1];
  }
  return ::testing::AssertionSuccess();
}

void expectTheKeyframesView(const FrameParams& f, const Keyframe& k) {
  OrbitView own = viewOf(k);
  own.azimuth = wrapAzimuth(own.azimuth);
  EXPECT_EQ(f.view.azimuth, own.azimuth);
  EXPECT_EQ(f.view.zenith, own.zenith);
  EXPECT_EQ(f.view.zoom, own.zoom);
  EXPECT_EQ(f.view.roll, own.roll);
  // The same camera as an image job of the keyframe, bit for bit.
  const Bounds3f box{{-1, -1, -1}, {1, 1, 1}};
  const Camera video(f.view, box, 16, 16), image(viewOf(k), box, 16, 16);
  EXPECT_EQ(length(video.eye() - image.eye()), 0.0f);
  EXPECT_EQ(length(video.up() - image.up()), 0.0f);
  EXPECT_EQ(length(video.right() - image.right()), 0.0f);
}

// Every frame the timeline puts on a keyframe (holds included) shows exactly that keyframe.
int expectEveryKeyframeFrameExact(const JobSpec& job, const std::vector<FrameParams>& frames) {
  const KeyframeTimeline timeline(job.keyframes, job.video);
  int on = 0;
  for (int i = 0; i < timeline.frameCount(); ++i) {
    const SegmentPosition pos = timeline.locate(timeline.frameTime(i));
    if (pos.fraction > 0) continue;
    SCOPED_TRACE(testing::Message() << "frame " << i << " on keyframe " << pos.segment);
    expectTheKeyframesView(frames[size_t(i)], job.keyframes[size_t(pos.segment)]);
    ++on;
  }
  return on;
}

}  // namespace

TEST(InterpolateFrames, SplineOverEitherPoleTurnsTheCameraEvenlyAndReachesEachKeyframeAsDefined) {
  // The path and its mirror image under the south pole: the upright
  // frame turns over at the pole; the camera turns the same amount per frame
  // all along instead (50 degrees of travel and a half-turn roll in 49 frames).
  for (float z0 : {40.0f, 140.0f}) {
    const float z1 = z0 < 90 ? 10 : 170;
    const std::vector<Keyframe> keys{spline(key(0, z0)), spline(key(180, z1))};
    const auto frames = interpolateFrames(videoJob(keys, 2, 25));
    ASSERT_EQ(frames.size(), 50u);
    const std::vector<float> t = turns(frames);
    EXPECT_TRUE(turnsEvenly(t, 4.0f)) << z0;
    const auto [lo, hi] = std::minmax_element(t.begin(), t.end());
    EXPECT_LT(*hi / *lo, 1.01f) << "one turn per frame";
    expectTheKeyframesView(frames.front(), keys[0]);
    expectTheKeyframesView(frames.back(), keys[1]);
    for (const FrameParams& f : frames) expectFinite(f);
  }
}

TEST(InterpolateFrames, CameraTurnsEvenlyNearAndAcrossThePoles) {
  struct Path {
    const char* name;
    std::vector<Keyframe> keys;
    double seconds;
  };
  const std::vector<Path> paths = {
      {"close pass", {spline(key(0, 10)), spline(key(170, 10))}, 2},
      {"pass 3.6 degrees off", {spline(key(0, 20)), spline(key(160, 20))}, 2},
      {"south pass", {spline(key(0, 160)), spline(key(160, 160))}, 2},
      {"stop on the pole", {spline(key(0, 40)), spline(key(200, 0)), spline(key(20, 40))}, 3},
      {"cross between others", {spline(key(0, 40)), spline(key(180, 10)), spline(key(180, 60))}, 3},
      {"circle the pole", {spline(key(0, 15)), spline(key(90, 15)), spline(key(180, 15)), spline(key(270, 15)),
                           spline(key(360, 15))}, 4.04},  // 101 frames: a keyframe every 25
  };
  for (const Path& p : paths) {
    const auto frames = interpolateFrames(videoJob(p.keys, p.seconds, 25));
    for (const FrameParams& f : frames) expectFinite(f);
    EXPECT_TRUE(turnsEvenly(turns(frames), 12.0f)) << p.name;
    EXPECT_EQ(expectEveryKeyframeFrameExact(videoJob(p.keys, p.seconds, 25), frames), int(p.keys.size()));
  }
}

TEST(InterpolateFrames, KeyframesInsideAPathAreShownExactly) {
  // Three keyframes over 2.1 s at 10 fps: the middle one is frame 10.
  Keyframe rolled = spline(key(360, 0, 1.5f));  // on the pole, azimuth a whole turn
  rolled.roll = -35;
  const std::vector<Keyframe> keys{spline(key(0, 40)), rolled, spline(key(20, 40))};
  const auto frames = interpolateFrames(videoJob(keys, 2.1, 10));
  ASSERT_EQ(frames.size(), 21u);
  expectTheKeyframesView(frames[0], keys[0]);
  expectTheKeyframesView(frames[10], keys[1]);
  expectTheKeyframesView(frames[20], keys[2]);
  EXPECT_TRUE(turnsEvenly(turns(frames), 40.0f));
}

TEST(InterpolateFrames, SplineAwayFromThePolesStaysUpright) {
  const std::vector<std::vector<Keyframe>> paths = {
      {spline(key(0, 60)), spline(key(90, 60)), spline(key(180, 60)), spline(key(270, 60)), spline(key(360, 60))},
      {spline(key(0, 90)), spline(key(60, 60)), spline(key(120, 90)), spline(key(180, 60))},
      {spline(key(0, 120)), spline(key(100, 150)), spline(key(200, 110))},
  };
  for (const auto& keys : paths)
    for (const FrameParams& f : interpolateFrames(videoJob(keys, 3, 10))) EXPECT_NEAR(f.view.roll, 0, 0.01);
}

TEST(InterpolateFrames, LinearAndSmoothStayUprightAndTurnTheRollTheShorterWay) {
  for (KeyframeEasing easing : {KeyframeEasing::Linear, KeyframeEasing::Smooth}) {
    Keyframe a = key(0, 40), pole = key(200, 0), c = key(20, 40);
    a.easing = pole.easing = easing;
    for (const FrameParams& f : interpolateFrames(videoJob({a, pole, c}, 2.1, 10))) EXPECT_EQ(f.view.roll, 0);
    Keyframe from = key(0, 60), to = key(90, 60);
    from.easing = easing;
    from.roll = 170;
    to.roll = -170;
    const auto frames = interpolateFrames(videoJob({from, to}, 2.1, 10));
    EXPECT_NEAR(std::abs(frames[10].view.roll), 180, 1e-3);  // through 180, not 0
    EXPECT_EQ(frames.back().view.roll, -170);
  }
}

TEST(InterpolateFrames, HoldsAndRepeatsOverThePoleStayContinuous) {
  Keyframe a = spline(key(0, 40)), b = spline(key(180, 10));
  a.hold = 0.4;
  // What <repeat count="2"> makes of it: a b a b, over the pole and back.
  const std::vector<Keyframe> keys{a, b, a, b};
  const auto frames = interpolateFrames(videoJob(keys, 4, 25));
  // About 50 degrees of travel and a half-turn roll per 27-frame segment; a
  // hold stops the camera, so only the size of each turn is bounded.
  const std::vector<float> t = turns(frames);
  for (size_t i = 0; i < t.size(); ++i) EXPECT_LT(t[i], 12.0f) << i;
  // Two holds of 10 frames on a, and each keyframe's own frame.
  EXPECT_GE(expectEveryKeyframeFrameExact(videoJob(keys, 4, 25), frames), 2 * 10 + 2);
}
