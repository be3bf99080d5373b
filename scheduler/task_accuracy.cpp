#include "scheduler/task_accuracy.h"

#include "farm/accuracy/output_accuracy.h"

namespace scheduler {

TaskAccuracy::TaskAccuracy(Database& db) : db_(db) {
  db_.exec(
      "CREATE TABLE IF NOT EXISTS task_accuracy (job_id INTEGER NOT NULL, idx INTEGER NOT NULL, tag TEXT NOT NULL, "
      "PRIMARY KEY (job_id, idx))");
}

void TaskAccuracy::set(int64_t job, int index, const std::string& tag) {
  Statement s = db_.prepare("INSERT OR REPLACE INTO task_accuracy (job_id, idx, tag) VALUES (?, ?, ?)");
  s.bind(1, job).bind(2, index).bind(3, tag);
  s.run();
}

std::map<int, std::string> TaskAccuracy::ofJob(int64_t job) {
  std::map<int, std::string> tags;
  Statement s = db_.prepare("SELECT idx, tag FROM task_accuracy WHERE job_id = ?");
  s.bind(1, job);
  while (s.step()) tags[int(s.integer(0))] = s.text(1);
  return tags;
}

std::string accuracyLineOf(const std::string& tag) {
  const std::optional<farm::OutputAccuracy> a = farm::parseAccuracyTag(tag);
  return a ? farm::accuracyLine(*a) : "";
}

std::string jobAccuracyLine(const std::map<int, std::string>& tags) {
  farm::OutputAccuracy all;
  for (const auto& [index, tag] : tags)
    if (const std::optional<farm::OutputAccuracy> a = farm::parseAccuracyTag(tag)) all.merge(*a);
  return all.outputs > 0 || all.estimated() ? farm::accuracyLine(all) : "";
}

}  // namespace scheduler
