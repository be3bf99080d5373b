#include "farm/animation/time_sample.h"

#include <gtest/gtest.h>

using namespace farm;

TEST(SampleTime, NearestStepRoundsHalfUpAndClamps) {
  EXPECT_EQ(sampleTime(1.5f, 5, false).step0, 2);
  EXPECT_EQ(sampleTime(1.49f, 5, false).step0, 1);
  EXPECT_EQ(sampleTime(-3, 5, false).step0, 0);
  EXPECT_EQ(sampleTime(10, 5, false).step0, 4);
  const TimeSample s = sampleTime(2.2f, 5, false);
  EXPECT_EQ(s.step1, s.step0);
  EXPECT_EQ(s.weight, 0);
  EXPECT_EQ(sampleTime(0.7f, 1, false).step0, 0);
  EXPECT_EQ(sampleTime(0.7f, 0, true).step1, 0);
}

TEST(SampleTime, BlendTakesFloorAndCeilWithTheWeightOfTheLater) {
  const TimeSample s = sampleTime(1.25f, 5, true);
  EXPECT_EQ(s.step0, 1);
  EXPECT_EQ(s.step1, 2);
  EXPECT_FLOAT_EQ(s.weight, 0.25f);
  const TimeSample whole = sampleTime(2, 5, true);
  EXPECT_EQ(whole.step0, 2);
  EXPECT_EQ(whole.step1, 2);
  EXPECT_EQ(whole.weight, 0);
  const TimeSample end = sampleTime(4.5f, 5, true);  // clamped to the last step
  EXPECT_EQ(end.step0, 4);
  EXPECT_EQ(end.step1, 4);
  EXPECT_EQ(end.weight, 0);
  EXPECT_EQ(sampleTime(3.999f, 5, true).step1, 4);
}
