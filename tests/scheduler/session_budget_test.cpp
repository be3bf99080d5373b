// The memory budget's arithmetic (scheduler/sessions/session_budget.h): what
// a session is charged on a node before and after it has said what it uses.
// WarmSession.AMemoryBudget* runs it with real sessions.
#include <gtest/gtest.h>

#include "scheduler/sessions/session_budget.h"

namespace {

using scheduler::SessionBudget;
constexpr uint64_t MiB = uint64_t(1) << 20;

TEST(SessionBudget, SizesReadAsTheOptionsWriteThem) {
  EXPECT_EQ(scheduler::sizeBytes("512M"), 512 * MiB);
  EXPECT_EQ(scheduler::sizeBytes("1G"), 1024 * MiB);
  EXPECT_EQ(scheduler::sizeBytes("1.5GB"), 1536 * MiB);
  EXPECT_EQ(scheduler::sizeBytes("96K"), 96u * 1024);
  EXPECT_EQ(scheduler::sizeBytes("1000"), 1000u);
  EXPECT_EQ(scheduler::sizeBytes("0"), 0u);
  for (const char* bad : {"", "G", "12X", "-1G", "lots"}) EXPECT_THROW(scheduler::sizeBytes(bad), std::invalid_argument) << bad;
}

TEST(SessionBudget, RanksOnNodesFollowTheHostList) {
  EXPECT_EQ(scheduler::ranksOnNodes("", 4), (std::map<std::string, int>{{"localhost", 4}}));
  EXPECT_EQ(scheduler::ranksOnNodes("node1:2,node2:1", 3), (std::map<std::string, int>{{"node1", 2}, {"node2", 1}}));
  EXPECT_EQ(scheduler::ranksOnNodes("a,a,b", 3), (std::map<std::string, int>{{"a", 2}, {"b", 1}}));
}

TEST(SessionBudget, ASessionIsChargedWhatItMayKeepUntilItsDatasetHasShownWhatItUses) {
  SessionBudget b(1024 * MiB, 64 * MiB);
  const uint64_t launcher = SessionBudget::kLauncherBytes;
  // Nothing known: its ranks there times (hold + 80 MiB, a rank's start until a session says).
  EXPECT_EQ(b.charge("a", 2, 0), 2 * (64 * MiB + SessionBudget::kRankStartBytes) + launcher);
  EXPECT_EQ(SessionBudget::kRankStartBytes, 80 * MiB);
  // A session's start says what a rank costs: 100 MiB for each of 2 ranks.
  b.learn("a", 2, 0, 200 * MiB);
  EXPECT_EQ(b.charge("a", 2, 0), 2 * (64 + 100) * MiB + launcher);
  // After a task, its dataset's sessions are charged what it used at its peak...
  b.learn("a", 2, 1, 250 * MiB);
  EXPECT_EQ(b.charge("a", 2, 0), 250 * MiB + launcher);
  EXPECT_EQ(b.charge("b", 2, 0), 2 * (64 + 100) * MiB + launcher);  // other datasets still by the estimate
  // ...the most that was ever seen, and never less than what a session reports itself.
  b.learn("a", 2, 2, 240 * MiB);
  EXPECT_EQ(b.charge("a", 2, 0), 250 * MiB + launcher);
  EXPECT_EQ(b.charge("a", 2, 400 * MiB), 400 * MiB + launcher);
  b.learn("a", 2, 3, 0);  // a farm-render that does not measure changes nothing
  EXPECT_EQ(b.charge("a", 2, 0), 250 * MiB + launcher);
}

}  // namespace
