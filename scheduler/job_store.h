// The durable queue: jobs and their tasks in SQLite (WAL, synchronous FULL),
// every change one transaction, so a kill -9 of the scheduler loses nothing
// that was answered. States follow proto State (queued, running, done,
// failed, cancelled).
//
// Order of work: priority (higher first), then the job served least recently
// (a job that just had a task launched waits for the others of its priority:
// a short job is not stuck behind a long video's chunks), then first in,
// first out, then task order. A job's assemble task runs after all its render
// tasks are done (a video's final encode may follow its segments from the
// first: nextFollowingAssembly).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scheduler/sqlite_db.h"

namespace scheduler {

enum class State { Queued = 1, Running = 2, Done = 3, Failed = 4, Cancelled = 5 };
const char* toString(State s);
inline bool isFinal(State s) { return s == State::Done || s == State::Failed || s == State::Cancelled; }

enum class TaskKind { Render, Assemble };
const char* toString(TaskKind k);

struct NewTask {
  TaskKind kind = TaskKind::Render;
  int first = -1, last = -1;  // frames or time steps; -1: the whole job
  int total = 1;              // frames, views or images it produces
  int ranks = 1;
  std::string output;         // relative to the job's folder
};

struct NewJob {
  std::string owner, requestId, name, kind, fileName, xml, unit, result;
  int priority = 0;
  int total = 0;
  std::vector<NewTask> tasks;
};

struct JobRow {
  int64_t id = 0;
  std::string owner, requestId, name, kind, fileName, xml, unit, result, error;
  int priority = 0, total = 0;
  State state = State::Queued;
  double submittedAt = 0, startedAt = 0, finishedAt = 0;
  std::string volfarmVersion;  // of the farm-scheduler that accepted the job ("" before versions were kept)
};

struct TaskRow {
  int64_t job = 0;
  int index = 0;
  TaskKind kind = TaskKind::Render;
  int first = -1, last = -1;
  std::string output, error, token, launchId;
  State state = State::Queued;
  int attempts = 0, failures = 0, done = 0, total = 0, ranks = 1;
  double startedAt = 0;
  std::string id() const { return std::to_string(job) + "/" + std::to_string(index); }
};

struct Submitted {
  int64_t job = 0;
  bool duplicate = false;  // the owner's request id was seen: the earlier job
};

class JobStore {
 public:
  explicit JobStore(const std::string& path);  // ":memory:" for tests

  Submitted submit(const NewJob& job, double now);
  std::optional<JobRow> job(int64_t id);
  std::optional<int64_t> jobOfRequest(const std::string& owner, const std::string& requestId);
  // Newest first; owner "" for everyone's.
  std::vector<JobRow> jobs(const std::string& owner, int limit = 1000);
  std::vector<TaskRow> tasks(int64_t job);
  std::optional<TaskRow> task(int64_t job, int index);
  std::vector<TaskRow> runningTasks();
  int activeJobsOf(const std::string& owner);  // queued or running

  // The next task that fits in `freeRanks`, in the queue's order; a task of
  // more ranks than `capacity` (what the nodes left hold) runs on that many.
  std::optional<TaskRow> nextRunnable(int freeRanks, int capacity = 1 << 30);
  // A running video's queued assemble task whose first segment is done: an
  // assembly that follows the segments as they come (--assembly-overlap).
  std::optional<TaskRow> nextFollowingAssembly();

  // A new attempt: running, attempts + 1, with its secret token; the job runs.
  // Returns the attempt number.
  int startAttempt(int64_t job, int index, const std::string& token, double now);
  void setLaunchId(int64_t job, int index, const std::string& launchId);
  void recordProgress(int64_t job, int index, int done, int total);
  // Ends the running attempt: outcome "done", "failed", "lost", "cancelled".
  void endAttempt(int64_t job, int index, const std::string& outcome, const std::string& error, double now);
  void taskDone(int64_t job, int index);
  // Back in the queue. `failed`: the attempt counts against --max-attempts
  // (a crash, a timeout); an attempt lost to the scheduler's own restart does not.
  void requeueTask(int64_t job, int index, const std::string& error, bool failed);
  // The task is out of attempts: it and its job fail; the job's other
  // unfinished tasks are cancelled. Returns those that were running.
  std::vector<TaskRow> failTask(int64_t job, int index, const std::string& jobError, double now);
  // True when every task of the job is done (then the job is done too).
  bool finishJobIfComplete(int64_t job, double now);
  bool allTasksDone(int64_t job);
  // The job and its unfinished tasks become cancelled. Returns the tasks
  // that were running (to be stopped).
  std::vector<TaskRow> cancel(int64_t job, double now);

  // The result's files (path relative to the result, "" when it is one file),
  // recorded when the job is done: what fetch lists.
  struct ResultFile {
    std::string path;
    int64_t size = 0;
    std::string sha256;
  };
  void setResultFiles(int64_t job, const std::vector<ResultFile>& files);
  std::vector<ResultFile> resultFiles(int64_t job);
  // Running jobs whose tasks are all done (a restart between the last task and the job).
  std::vector<int64_t> completeRunningJobs();

  std::string setting(const std::string& key, const std::string& fallback = "");
  void setSetting(const std::string& key, const std::string& value);

  Database& database() { return db_; }

 private:
  void setJobState(int64_t job, State state, const std::string& error, double now);
  Database db_;
};

}  // namespace scheduler
