// Progress reports: frames done / total and an ETA, through the callback the
// scheduler will use.
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "farm/core/progress.h"

TEST(Progress, ReportsEveryStepWithDoneTotalAndAnEta) {
  std::vector<farm::Progress> seen;
  farm::ProgressMeter meter("video frames", 4, [&](const farm::Progress& p) { seen.push_back(p); });
  for (int i = 0; i < 4; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    meter.advance();
  }
  ASSERT_EQ(seen.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(seen[size_t(i)].stage, "video frames");
    EXPECT_EQ(seen[size_t(i)].done, i + 1);
    EXPECT_EQ(seen[size_t(i)].total, 4);
    EXPECT_GE(seen[size_t(i)].etaSeconds, 0.0);
  }
  // The ETA is the mean time per step so far times the steps left.
  EXPECT_GT(seen[0].etaSeconds, seen[2].etaSeconds);
  EXPECT_EQ(seen[3].etaSeconds, 0.0);
  EXPECT_GE(seen[3].elapsedSeconds, 0.02);
}
