// What each finished task said of its error (docs/accuracy.md): the
// farm::accuracyTag its farm-render sent with its result, kept in a table of
// its own in the queue's database, and the job's worst of them for
// farm-client status.
#pragma once

#include <map>
#include <string>

#include "scheduler/sqlite_db.h"

namespace scheduler {

class TaskAccuracy {
 public:
  explicit TaskAccuracy(Database& db);  // creates its table when missing

  void set(int64_t job, int index, const std::string& tag);
  std::map<int, std::string> ofJob(int64_t job);  // task index -> tag

 private:
  Database& db_;
};

// "estimated psnr ..." of one tag ("" when it is not one), and the worst of a job's.
std::string accuracyLineOf(const std::string& tag);
std::string jobAccuracyLine(const std::map<int, std::string>& tags);

}  // namespace scheduler
