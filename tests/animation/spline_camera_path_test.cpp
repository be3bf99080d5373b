#include "farm/animation/spline_camera_path.h"

#include <gtest/gtest.h>

#include <cmath>

#include "animation_test_util.h"
#include "farm/animation/orbit_angles.h"

using namespace farm;
using farm::test::key;

TEST(OrbitAngles, ShorterArcAndWrapping) {
  EXPECT_FLOAT_EQ(shortestAzimuthDelta(350, 10), 20);
  EXPECT_FLOAT_EQ(shortestAzimuthDelta(10, 350), -20);
  EXPECT_FLOAT_EQ(shortestAzimuthDelta(0, 180), 180);  // the tie goes the positive way
  EXPECT_FLOAT_EQ(lerpAzimuth(350, 10, 0.75f), 5);
  EXPECT_FLOAT_EQ(wrapAzimuth(-90), 270);
  EXPECT_FLOAT_EQ(wrapAzimuth(720), 0);
}

TEST(OrbitAngles, RoundTripAndPoles) {
  const OrbitView v = anglesOf(orbitDirection(123, 45) * 3.0f, OrbitView{});
  EXPECT_NEAR(v.azimuth, 123, 1e-3);
  EXPECT_NEAR(v.zenith, 45, 1e-3);
  const OrbitView previous{77, 5, 2};
  const OrbitView north = anglesOf(Vec3f{0, 0, 1}, previous);
  EXPECT_EQ(north.azimuth, 77);  // undefined on the axis: kept
  EXPECT_EQ(north.zenith, 0);
  EXPECT_EQ(anglesOf(Vec3f{0, 0, -2}, previous).zenith, 180);
  const OrbitView centre = anglesOf(Vec3f{}, previous);  // no direction at all: all kept
  EXPECT_EQ(centre.azimuth, 77);
  EXPECT_EQ(centre.zenith, 5);
}

TEST(SplineCameraPath, SegmentLengthIsTheArcOnTheSphere) {
  const SplineCameraPath path({key(0, 90), key(90, 90)});
  EXPECT_NEAR(path.segmentLength(0), kPi / 2, 1e-3);  // a quarter of the equator
  const OrbitView mid = path.at(0, 0.5, OrbitView{});
  EXPECT_NEAR(mid.azimuth, 45, 0.05);
  EXPECT_NEAR(mid.zenith, 90, 1e-3);
}

TEST(SplineCameraPath, ZoomFollowsItsOwnCurveAndStaysPositive) {
  const SplineCameraPath path({key(0, 90, 1), key(0, 90, 0.01f), key(0, 90, 8)});
  for (double f = 0; f <= 1.0; f += 0.05) {
    EXPECT_GT(path.at(0, f, OrbitView{}).zoom, 0);
    EXPECT_GT(path.at(1, f, OrbitView{}).zoom, 0);
  }
  EXPECT_NEAR(path.at(1, 1, OrbitView{}).zoom, 8, 1e-4);
}

TEST(OrbitAngles, RollTakesTheShorterArcInMinus180To180) {
  EXPECT_FLOAT_EQ(lerpRoll(10, 30, 0.5f), 20);
  EXPECT_FLOAT_EQ(lerpRoll(170, -170, 0.5f), 180);  // through 180, not through 0
  EXPECT_FLOAT_EQ(lerpRoll(170, -170, 0.75f), -175);
  EXPECT_FLOAT_EQ(lerpRoll(-90, 90, 0), -90);
}

TEST(OrbitAngles, ViewWithUpFindsTheRollOfAFrameAndMakesUpForTheAxis) {
  for (const OrbitView v : {OrbitView{123, 45, 1, 30}, OrbitView{10, 100, 1, -170}, OrbitView{300, 179, 2, 90}}) {
    const OrbitFrame f = orbitFrame(v);
    const OrbitView back = viewWithUp(f.position * 2.0f, f.up, OrbitView{});
    EXPECT_NEAR(back.azimuth, v.azimuth, 1e-3);
    EXPECT_NEAR(back.zenith, v.zenith, 1e-3);
    EXPECT_NEAR(back.roll, v.roll, 1e-3);
  }
  // On the axis the azimuth is kept, and the roll gives the same frame anyway.
  const OrbitFrame pole = orbitFrame({200, 0, 1, 25});
  const OrbitView kept = viewWithUp(pole.position, pole.up, OrbitView{35, 3, 1, 0});
  EXPECT_EQ(kept.azimuth, 35);
  EXPECT_LT(length(orbitFrame(kept).up - pole.up), 1e-5);
  EXPECT_LT(length(orbitFrame(kept).right - pole.right), 1e-5);
}

TEST(SplineCameraPath, SpreadsHalfATurnOverAPoleAndNothingAwayFromIt) {
  using farm::test::spline;
  // Straight over a pole the upright frame turns over: that half turn is spread.
  EXPECT_NEAR(std::abs(SplineCameraPath({key(0, 40), key(180, 10)}).spreadRoll(0)), 180, 0.01);
  EXPECT_NEAR(std::abs(SplineCameraPath({key(0, 140), key(180, 170)}).spreadRoll(0)), 180, 0.01);
  // Arriving turned over, as the path carries the camera there: nothing to spread.
  Keyframe over = key(180, 10);
  over.roll = 180;
  EXPECT_NEAR(SplineCameraPath({key(0, 40), over}).spreadRoll(0), 0, 0.01);
  // A close pass: most of a half turn.
  EXPECT_GT(std::abs(SplineCameraPath({key(0, 10), key(170, 10)}).spreadRoll(0)), 160);
  // Away from the poles the camera stays upright: nothing to spread.
  const SplineCameraPath orbit({key(0, 60), key(90, 60), key(180, 60), key(270, 60), key(360, 60)});
  for (int s = 0; s < 4; ++s) EXPECT_NEAR(orbit.spreadRoll(s), 0, 1e-3) << s;
  EXPECT_NEAR(SplineCameraPath({key(0, 40), key(0, 80)}).spreadRoll(0), 0, 1e-3);  // along a meridian
}

TEST(SplineCameraPath, ArrivesAtAKeyframesOwnRollAndSpreadsItEvenly) {
  Keyframe a = key(0, 90), b = key(60, 90);
  b.roll = 40;
  const SplineCameraPath path({a, b});
  EXPECT_NEAR(path.spreadRoll(0), 40, 1e-3);
  EXPECT_NEAR(path.at(0, 0.5, OrbitView{}).roll, 20, 1e-3);  // the equator: upright is the carried frame
  EXPECT_NEAR(path.at(0, 0.25, OrbitView{}).roll, 10, 1e-3);
  const OrbitView end = path.at(0, 1, OrbitView{});
  EXPECT_NEAR(end.roll, 40, 1e-3);
  EXPECT_NEAR(end.azimuth, 60, 1e-3);
}
