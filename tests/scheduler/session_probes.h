// What the tests of warm sessions read off a farm: the attempts of a job's
// tasks (the queue), the sessions the scheduler started (its log), a
// session's ranks (their processes), and a fetched video against the single run's.
#pragma once

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <map>
#include <regex>
#include <string>
#include <vector>

#include "tests/scheduler/farm_harness.h"
#include "tests/scheduler/reference_run.h"

namespace farmtest {

// Attempts per task of a job, from the queue.
inline std::map<int, int> attemptsPerTask(const fs::path& db, int job) {
  std::map<int, int> n;
  sqlite3* h = nullptr;
  sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h, "SELECT idx, COUNT(*) FROM attempts WHERE job_id = ? GROUP BY idx", -1, &s, nullptr);
  sqlite3_bind_int(s, 1, job);
  while (sqlite3_step(s) == SQLITE_ROW) n[sqlite3_column_int(s, 0)] = sqlite3_column_int(s, 1);
  sqlite3_finalize(s);
  sqlite3_close(h);
  return n;
}

// The ids of the sessions the scheduler started, in order.
inline std::vector<std::string> sessionsStarted(const Farm& farm) {
  std::vector<std::string> ids;
  const std::string log = farm.schedulerLog();
  static const std::regex started("session ([0-9]+): started");
  for (auto it = std::sregex_iterator(log.begin(), log.end(), started); it != std::sregex_iterator(); ++it)
    ids.push_back((*it)[1]);
  return ids;
}

// The farm-render ranks of a session (not mpirun).
inline std::vector<pid_t> ranksOf(const std::string& session) {
  std::vector<pid_t> ranks;
  for (pid_t p : processesMentioning("--session-id " + session + " "))
    if (readProcFile(p, "comm").rfind("farm-render", 0) == 0) ranks.push_back(p);
  return ranks;
}

inline void expectSingleRunsFrames(Farm& farm, const std::string& id, const std::string& xml, size_t count) {
  const fs::path out = farm.dir / ("fetched-" + id + ".mkv");
  ASSERT_EQ(farm.client({"fetch", id, "-o", out.string()}).exitCode, 0);
  const fs::path single = singleRun(farm.dir, xml, "single-" + id + ".mkv");
  const auto a = decodedFrames(out), b = decodedFrames(single);
  ASSERT_EQ(a.size(), count);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].rgb, b[i].rgb) << "frame " << i;
}

// Waits until a render task of the job runs in a session (its reporter said hello); the session's id.
inline std::string runningSession(Farm& farm, const std::string& task, double seconds) {
  std::string session;
  eventually(
      [&] {
        const auto ids = sessionsStarted(farm);
        if (ids.empty() || farm.schedulerLog().find("task " + task + " attempt 1: farm-render pid") == std::string::npos)
          return false;
        session = ids.back();
        return ranksOf(session).size() == 2;
      },
      seconds);
  return session;
}


}  // namespace farmtest
