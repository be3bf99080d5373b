#include "farm/animation/keyframe_timeline.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "animation_test_util.h"

using namespace farm;
using farm::test::key;

TEST(VideoFrameCount, RoundsHalfUpAndIsAtLeastOne) {
  VideoSpec v;
  v.duration = 2.5, v.fps = 25;  // 62.5
  EXPECT_EQ(videoFrameCount(v), 63);
  v.duration = 4, v.fps = 25;
  EXPECT_EQ(videoFrameCount(v), 100);
  v.duration = 2, v.fps = 29.97;  // 59.94
  EXPECT_EQ(videoFrameCount(v), 60);
  v.duration = 0.001, v.fps = 25;
  EXPECT_EQ(videoFrameCount(v), 1);
}

TEST(KeyframeTimeline, SpreadsKeyframesEvenlyFromFirstToLastFrame) {
  const KeyframeTimeline t({key(0, 90), key(90, 90), key(180, 90)}, farm::test::videoJob({}, 4, 25).video);
  ASSERT_EQ(t.frameCount(), 100);
  EXPECT_DOUBLE_EQ(t.animationEnd(), 99 / 25.0);
  EXPECT_DOUBLE_EQ(t.arriveTime(0), 0);
  EXPECT_NEAR(t.arriveTime(1), t.animationEnd() / 2, 1e-12);
  EXPECT_NEAR(t.arriveTime(2), t.animationEnd(), 1e-12);
  EXPECT_EQ(t.locate(t.frameTime(99)).segment, 2);  // the last frame is on the last keyframe
  EXPECT_EQ(t.locate(t.frameTime(99)).fraction, 0);
}

TEST(KeyframeTimeline, HoldsAndExplicitTransitionsLeaveTheRestToTheOthers) {
  std::vector<Keyframe> keys{key(0, 90), key(90, 90), key(180, 90)};
  keys[0].hold = 1;
  keys[0].transition = 0.5;
  keys[1].hold = 0.5;
  VideoSpec v;
  v.duration = 4.04, v.fps = 25;  // 101 frames: the span is exactly 4 s
  const KeyframeTimeline t(keys, v);
  ASSERT_NEAR(t.animationEnd(), 4, 1e-12);
  EXPECT_NEAR(t.leaveTime(0), 1, 1e-12);
  EXPECT_NEAR(t.arriveTime(1), 1.5, 1e-12);
  EXPECT_NEAR(t.leaveTime(1), 2, 1e-12);
  EXPECT_NEAR(t.transitionTime(1), 2, 1e-12);  // the implicit segment takes the remaining 2 s
  // Held: the first keyframe exactly, until its hold ends.
  EXPECT_EQ(t.locate(0.99).segment, 0);
  EXPECT_EQ(t.locate(0.99).fraction, 0);
  EXPECT_NEAR(t.locate(1.25).fraction, 0.5, 1e-9);
  EXPECT_NEAR(t.locate(3).fraction, 0.5, 1e-9);
  EXPECT_EQ(t.locate(3).segment, 1);
}

TEST(KeyframeTimeline, ScalesExplicitTimesDownWhenTheyExceedTheDuration) {
  std::vector<Keyframe> keys{key(0, 90), key(90, 90), key(180, 90)};
  keys[0].hold = 2;
  keys[0].transition = 4;
  keys[1].hold = 2;  // 8 s asked of a 2 s span; segment 1 is implicit
  VideoSpec v;
  v.duration = 2.04, v.fps = 25;  // span 2 s
  const KeyframeTimeline t(keys, v);
  EXPECT_NEAR(t.leaveTime(0), 0.5, 1e-12);
  EXPECT_NEAR(t.arriveTime(1), 1.5, 1e-12);
  EXPECT_NEAR(t.leaveTime(1), 2.0, 1e-12);
  EXPECT_NEAR(t.transitionTime(1), 0, 1e-12);  // implicit segments get nothing
  EXPECT_NEAR(t.arriveTime(2), t.animationEnd(), 1e-12);
}

TEST(KeyframeTimeline, AllExplicitWithTimeLeftHoldsTheLastKeyframe) {
  std::vector<Keyframe> keys{key(0, 90), key(90, 90)};
  keys[0].transition = 1;
  VideoSpec v;
  v.duration = 3.04, v.fps = 25;  // span 3 s
  const KeyframeTimeline t(keys, v);
  EXPECT_NEAR(t.arriveTime(1), 1, 1e-12);
  EXPECT_EQ(t.locate(2.5).segment, 1);
  EXPECT_EQ(t.locate(2.5).fraction, 0);
}

TEST(KeyframeTimeline, ZeroLengthSegmentJumpsToTheLaterKeyframe) {
  std::vector<Keyframe> keys{key(0, 90), key(90, 90), key(180, 90)};
  keys[0].hold = 1;
  keys[0].transition = 0;
  VideoSpec v;
  v.duration = 3.04, v.fps = 25;
  const KeyframeTimeline t(keys, v);
  EXPECT_NEAR(t.arriveTime(1), 1, 1e-12);
  EXPECT_EQ(t.locate(0.96).segment, 0);
  EXPECT_EQ(t.locate(1.0).segment, 1);  // the tie goes to keyframe 1
  EXPECT_EQ(t.locate(1.0).fraction, 0);
  EXPECT_NEAR(t.locate(2.0).fraction, 0.5, 1e-9);
}

TEST(KeyframeTimeline, RefusesNoKeyframesAndBadFps) {
  VideoSpec v;
  EXPECT_THROW(KeyframeTimeline({}, v), std::invalid_argument);
  v.fps = 0;
  EXPECT_THROW(KeyframeTimeline({key(0, 90)}, v), std::invalid_argument);
}
