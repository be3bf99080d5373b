// The soak's short form (tests/scheduler/farm_soak.h; the long one is
// bench/bench_soak): 8 clients, 60 small jobs over 40 s, a session's rank
// killed every 5 s on average.
#include <gtest/gtest.h>

#include "tests/scheduler/farm_soak.h"

using namespace farmtest;

TEST(Soak, EightClientsWhileSessionsAreKilled) {
  SoakOptions o;
  o.clients = 8;
  o.jobs = 60;
  o.seconds = 40;
  o.killEvery = 5;
  o.drainSeconds = 120;
  const SoakReport r = runSoak("soak", o);
  for (const std::string& p : r.problems) ADD_FAILURE() << p;
  EXPECT_EQ(r.done + r.failed, o.jobs);
  EXPECT_GT(r.kills, 0) << "no session was killed: the soak tested nothing of its faults";
  EXPECT_GT(r.retried, 0) << "no task was retried after a kill";
  std::printf("soak: %d jobs (%d done, %d failed) in %.0f s, %d kills, %d attempts (%d retries); sessions %d started, %d "
              "evicted, %d reused for another dataset; submit to done p50 %.2f s, p99 %.2f s\n",
              o.jobs, r.done, r.failed, r.wall, r.kills, r.attempts, r.retried, r.sessionsStarted, r.sessionsEvicted,
              r.sessionsReused, r.p50, r.p99);
}
