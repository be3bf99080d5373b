// Where the cameras stand and how many files a samples job writes.
#include <gtest/gtest.h>

#include <set>

#include "farm/samples/sample_layout.h"

namespace farm {
namespace {

JobSpec samplesJob(int zenith, int azimuth, int curves, int timesteps, bool poleAware = false) {
  JobSpec job;
  job.kind = JobKind::Samples;
  job.dataset.timesteps = timesteps;
  job.samples.zenithSteps = zenith;
  job.samples.azimuthSteps = azimuth;
  job.samples.width = 256;
  job.samples.height = 256;
  job.samples.poleAware = poleAware;
  job.samples.depth = false;
  job.transfer.curves = curves;
  return job;
}

TEST(SampleLayout, FileCountIsTimestepsTimesRingsTimesChannelGroups) {
  for (int curves = 1; curves <= 7; ++curves)
    for (int t = 1; t <= 3; ++t) {
      const SampleLayout l = makeSampleLayout(samplesJob(5, 18, curves, t), t);
      EXPECT_EQ(l.fileCount(), t * 5 * ((curves + 2) / 3)) << curves << " curves, " << t << " steps";
    }
  EXPECT_EQ(makeSampleLayout(samplesJob(5, 18, 6, 1), 1).fileCount(), 10);  // the thesis: two JPEGs per ring
  JobSpec withExtras = samplesJob(3, 6, 4, 2);
  withExtras.keyframes.emplace_back();  // a colour transfer function: one colour strip per ring
  withExtras.samples.depth = true;      // five kinds of layer strip per ring and channel group
  EXPECT_EQ(makeSampleLayout(withExtras, 2).fileCount(), 2 * 3 * (2 * (1 + 5) + 1));
}

TEST(SampleLayout, RingsStrictlyInsideThePolesAndAzimuthsInOrder) {
  const SampleLayout l = makeSampleLayout(samplesJob(5, 18, 6, 1), 1);
  ASSERT_EQ(l.rings.size(), 5u);
  const float expected[] = {18, 54, 90, 126, 162};
  for (size_t r = 0; r < 5; ++r) {
    EXPECT_FLOAT_EQ(l.rings[r].zenith, expected[r]);
    EXPECT_GT(l.rings[r].zenith, 0);
    EXPECT_LT(l.rings[r].zenith, 180);
    ASSERT_EQ(l.rings[r].views(), 18);
    EXPECT_EQ(l.rings[r].azimuths.front(), 0.0f);
    for (int k = 1; k < 18; ++k) EXPECT_NEAR(l.rings[r].azimuths[size_t(k)] - l.rings[r].azimuths[size_t(k) - 1], 20.0f, 1e-4);
    EXPECT_LT(l.rings[r].azimuths.back(), 360.0f);
  }
  // One ring is the equator.
  EXPECT_FLOAT_EQ(makeSampleLayout(samplesJob(1, 4, 1, 1), 1).rings[0].zenith, 90);
}

TEST(SampleLayout, PoleAwareViewsFollowSinZenithAndSavePixels) {
  const SampleLayout full = makeSampleLayout(samplesJob(5, 18, 6, 1), 1);
  const SampleLayout pole = makeSampleLayout(samplesJob(5, 18, 6, 1, true), 1);
  // round(18 sin 18) = round(5.56) = 6, round(18 sin 54) = round(14.56) = 15, 18 at the equator.
  const int expected[] = {6, 15, 18, 15, 6};
  for (size_t r = 0; r < 5; ++r) EXPECT_EQ(pole.rings[r].views(), expected[r]) << "ring " << r;
  EXPECT_EQ(full.views(), 90);
  EXPECT_EQ(pole.views(), 60);
  EXPECT_EQ(full.pixelsPerTimestep(), int64_t(90) * 256 * 256);
  EXPECT_EQ(pole.pixelsPerTimestep(), int64_t(60) * 256 * 256);
  EXPECT_EQ(pole.fullLayoutPixels(), full.pixelsPerTimestep());
  // Each view covers about the same azimuth arc length: sin(zenith) * 360 / n.
  for (const SampleRing& r : pole.rings) {
    const double arc = std::sin(double(r.zenith) * M_PI / 180.0) * 360.0 / r.views();
    EXPECT_NEAR(arc, 20.0, 20.0 * 0.1) << "ring at zenith " << r.zenith;
  }
  // Never fewer than one view, even at a steep ring.
  EXPECT_EQ(poleAwareViews(18, 0.5f), 1);
  // Same file count: still one strip per ring and channel group.
  EXPECT_EQ(pole.fileCount(), full.fileCount());
}

TEST(SampleLayout, ViewRectsTileTheStripWithoutOverlap) {
  const SampleLayout l = makeSampleLayout(samplesJob(5, 18, 6, 1, true), 1);
  for (int r = 0; r < int(l.rings.size()); ++r) {
    EXPECT_EQ(l.stripWidth(r), l.rings[size_t(r)].views() * 256);
    int64_t area = 0;
    for (int v = 0; v < l.rings[size_t(r)].views(); ++v) {
      const Rect2i rect = l.viewRect(r, v);
      EXPECT_EQ(rect, (Rect2i{v * 256, 0, (v + 1) * 256, 256}));
      EXPECT_LE(rect.x1, l.stripWidth(r));
      if (v > 0) {
        EXPECT_TRUE(rect.intersect(l.viewRect(r, v - 1)).empty());
      }
      area += rect.area();
    }
    EXPECT_EQ(area, int64_t(l.stripWidth(r)) * 256);
  }
}

TEST(SampleLayout, NamesSayTimeRingAndCurves) {
  EXPECT_EQ(curveStripName(3, 2, 0, 6), "t0003_ring2_curves0-2.jpg");
  EXPECT_EQ(curveStripName(3, 2, 1, 6), "t0003_ring2_curves3-5.jpg");
  EXPECT_EQ(curveStripName(0, 0, 1, 4), "t0000_ring0_curves3-3.jpg");
  EXPECT_EQ(colorStripName(12, 4), "t0012_ring4_color.jpg");
  EXPECT_EQ(layerStripName(1, 0, "run-depth", 1, 5), "t0001_ring0_run-depth_curves3-4.jpg");
  std::set<std::string> names;
  for (int t = 0; t < 3; ++t)
    for (int r = 0; r < 5; ++r)
      for (int g = 0; g < 2; ++g) names.insert(curveStripName(t, r, g, 6));
  EXPECT_EQ(names.size(), 30u);
}

TEST(SampleLayout, TimeStepRangeIsResolvedAndChecked) {
  JobSpec job = samplesJob(2, 2, 3, 4);
  job.samples.firstTimestep = 1;
  job.samples.lastTimestep = -1;  // "the last one"
  EXPECT_EQ(makeSampleLayout(job, 4).timesteps, (std::vector<int>{1, 2, 3}));
  job.samples.lastTimestep = 4;
  EXPECT_THROW(makeSampleLayout(job, 4), std::invalid_argument);
  job.samples.lastTimestep = 2;
  job.transfer.kind = TransferKind::Piecewise;
  EXPECT_THROW(makeSampleLayout(job, 4), std::invalid_argument);
}

}  // namespace
}  // namespace farm
