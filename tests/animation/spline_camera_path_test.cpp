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
