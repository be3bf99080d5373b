#include "scheduler/job_store.h"

#include <stdexcept>

#include "farm/core/version.h"

namespace scheduler {

namespace {

constexpr char kSchema[] = R"(
CREATE TABLE IF NOT EXISTS jobs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  owner TEXT NOT NULL,
  request_id TEXT NOT NULL,
  name TEXT NOT NULL,
  kind TEXT NOT NULL,
  file_name TEXT NOT NULL,
  xml TEXT NOT NULL,
  unit TEXT NOT NULL,
  result TEXT NOT NULL,
  priority INTEGER NOT NULL,
  total INTEGER NOT NULL,
  state INTEGER NOT NULL,
  error TEXT NOT NULL DEFAULT '',
  submitted_at REAL NOT NULL,
  started_at REAL NOT NULL DEFAULT 0,
  finished_at REAL NOT NULL DEFAULT 0,
  last_served REAL NOT NULL DEFAULT 0,
  volfarm_version TEXT NOT NULL DEFAULT '',
  UNIQUE (owner, request_id)
);
CREATE TABLE IF NOT EXISTS tasks (
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  idx INTEGER NOT NULL,
  kind INTEGER NOT NULL,
  first INTEGER NOT NULL,
  last INTEGER NOT NULL,
  output TEXT NOT NULL,
  ranks INTEGER NOT NULL,
  state INTEGER NOT NULL,
  attempts INTEGER NOT NULL DEFAULT 0,
  failures INTEGER NOT NULL DEFAULT 0,
  error TEXT NOT NULL DEFAULT '',
  done INTEGER NOT NULL DEFAULT 0,
  total INTEGER NOT NULL,
  token TEXT NOT NULL DEFAULT '',
  launch_id TEXT NOT NULL DEFAULT '',
  started_at REAL NOT NULL DEFAULT 0,
  PRIMARY KEY (job_id, idx)
);
CREATE INDEX IF NOT EXISTS tasks_by_state ON tasks (state);
CREATE TABLE IF NOT EXISTS attempts (
  job_id INTEGER NOT NULL,
  idx INTEGER NOT NULL,
  attempt INTEGER NOT NULL,
  started_at REAL NOT NULL,
  ended_at REAL NOT NULL DEFAULT 0,
  outcome TEXT NOT NULL DEFAULT 'running',
  error TEXT NOT NULL DEFAULT '',
  launch_id TEXT NOT NULL DEFAULT '',
  PRIMARY KEY (job_id, idx, attempt)
);
CREATE TABLE IF NOT EXISTS results (
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  path TEXT NOT NULL,
  size INTEGER NOT NULL,
  sha256 TEXT NOT NULL,
  PRIMARY KEY (job_id, path)
);
CREATE TABLE IF NOT EXISTS settings (key TEXT PRIMARY KEY, value TEXT NOT NULL);
)";

constexpr char kJobColumns[] =
    "id, owner, request_id, name, kind, file_name, xml, unit, result, error, priority, total, state, submitted_at, "
    "started_at, finished_at, volfarm_version";
constexpr char kTaskColumns[] =
    "job_id, idx, kind, first, last, output, error, token, launch_id, state, attempts, done, total, ranks, started_at, "
    "failures";
// The same, of a task aliased t (joined with its job).
constexpr char kTaskColumnsOfT[] =
    "t.job_id, t.idx, t.kind, t.first, t.last, t.output, t.error, t.token, t.launch_id, t.state, t.attempts, t.done, "
    "t.total, t.ranks, t.started_at, t.failures";

JobRow jobOf(const Statement& s) {
  JobRow j;
  j.id = s.integer(0);
  j.owner = s.text(1);
  j.requestId = s.text(2);
  j.name = s.text(3);
  j.kind = s.text(4);
  j.fileName = s.text(5);
  j.xml = s.text(6);
  j.unit = s.text(7);
  j.result = s.text(8);
  j.error = s.text(9);
  j.priority = int(s.integer(10));
  j.total = int(s.integer(11));
  j.state = State(s.integer(12));
  j.submittedAt = s.real(13);
  j.startedAt = s.real(14);
  j.finishedAt = s.real(15);
  j.volfarmVersion = s.text(16);
  return j;
}

TaskRow taskOf(const Statement& s) {
  TaskRow t;
  t.job = s.integer(0);
  t.index = int(s.integer(1));
  t.kind = TaskKind(s.integer(2));
  t.first = int(s.integer(3));
  t.last = int(s.integer(4));
  t.output = s.text(5);
  t.error = s.text(6);
  t.token = s.text(7);
  t.launchId = s.text(8);
  t.state = State(s.integer(9));
  t.attempts = int(s.integer(10));
  t.done = int(s.integer(11));
  t.total = int(s.integer(12));
  t.ranks = int(s.integer(13));
  t.startedAt = s.real(14);
  t.failures = int(s.integer(15));
  return t;
}

std::vector<TaskRow> taskRows(Statement& s) {
  std::vector<TaskRow> rows;
  while (s.step()) rows.push_back(taskOf(s));
  return rows;
}

}  // namespace

const char* toString(State s) {
  switch (s) {
    case State::Queued: return "queued";
    case State::Running: return "running";
    case State::Done: return "done";
    case State::Failed: return "failed";
    case State::Cancelled: return "cancelled";
  }
  return "unknown";
}

const char* toString(TaskKind k) { return k == TaskKind::Render ? "render" : "assemble"; }

JobStore::JobStore(const std::string& path) : db_(path) {
  db_.exec(kSchema);
  // A queue from before jobs recorded the version that accepted them: '' for its jobs.
  Statement column = db_.prepare("SELECT 1 FROM pragma_table_info('jobs') WHERE name = 'volfarm_version'");
  if (!column.step()) db_.exec("ALTER TABLE jobs ADD COLUMN volfarm_version TEXT NOT NULL DEFAULT ''");
}

Submitted JobStore::submit(const NewJob& job, double now) {
  Transaction tx(db_);
  {
    Statement seen = db_.prepare("SELECT id FROM jobs WHERE owner = ? AND request_id = ?");
    seen.bind(1, job.owner).bind(2, job.requestId);
    if (!job.requestId.empty() && seen.step()) return {seen.integer(0), true};
  }
  Statement ins = db_.prepare(
      "INSERT INTO jobs (owner, request_id, name, kind, file_name, xml, unit, result, priority, total, state, "
      "submitted_at, volfarm_version) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  ins.bind(1, job.owner).bind(2, job.requestId).bind(3, job.name).bind(4, job.kind).bind(5, job.fileName);
  ins.bind(6, job.xml).bind(7, job.unit).bind(8, job.result).bind(9, job.priority).bind(10, job.total);
  ins.bind(11, int(State::Queued)).bind(12, now).bind(13, farm::versionString());
  ins.run();
  const int64_t id = db_.lastInsertId();
  Statement task = db_.prepare(
      "INSERT INTO tasks (job_id, idx, kind, first, last, output, ranks, state, total) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
  for (size_t i = 0; i < job.tasks.size(); ++i) {
    const NewTask& t = job.tasks[i];
    task.reset();
    task.bind(1, id).bind(2, int(i)).bind(3, int(t.kind)).bind(4, t.first).bind(5, t.last).bind(6, t.output);
    task.bind(7, t.ranks).bind(8, int(State::Queued)).bind(9, t.total);
    task.run();
  }
  tx.commit();
  return {id, false};
}

std::optional<JobRow> JobStore::job(int64_t id) {
  Statement s = db_.prepare(std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return jobOf(s);
}

std::optional<int64_t> JobStore::jobOfRequest(const std::string& owner, const std::string& requestId) {
  Statement s = db_.prepare("SELECT id FROM jobs WHERE owner = ? AND request_id = ?");
  s.bind(1, owner).bind(2, requestId);
  if (requestId.empty() || !s.step()) return std::nullopt;
  return s.integer(0);
}

std::vector<JobRow> JobStore::jobs(const std::string& owner, int limit) {
  Statement s = db_.prepare(std::string("SELECT ") + kJobColumns +
                            " FROM jobs WHERE (? = '' OR owner = ?) ORDER BY id DESC LIMIT ?");
  s.bind(1, owner).bind(2, owner).bind(3, limit);
  std::vector<JobRow> rows;
  while (s.step()) rows.push_back(jobOf(s));
  return rows;
}

std::vector<TaskRow> JobStore::tasks(int64_t job) {
  Statement s = db_.prepare(std::string("SELECT ") + kTaskColumns + " FROM tasks WHERE job_id = ? ORDER BY idx");
  s.bind(1, job);
  return taskRows(s);
}

std::optional<TaskRow> JobStore::task(int64_t job, int index) {
  Statement s = db_.prepare(std::string("SELECT ") + kTaskColumns + " FROM tasks WHERE job_id = ? AND idx = ?");
  s.bind(1, job).bind(2, index);
  if (!s.step()) return std::nullopt;
  return taskOf(s);
}

std::vector<TaskRow> JobStore::runningTasks() {
  Statement s = db_.prepare(std::string("SELECT ") + kTaskColumns + " FROM tasks WHERE state = ? ORDER BY job_id, idx");
  s.bind(1, int(State::Running));
  return taskRows(s);
}

int JobStore::activeJobsOf(const std::string& owner) {
  Statement s = db_.prepare("SELECT COUNT(*) FROM jobs WHERE owner = ? AND state IN (?, ?)");
  s.bind(1, owner).bind(2, int(State::Queued)).bind(3, int(State::Running));
  s.step();
  return int(s.integer(0));
}

std::optional<TaskRow> JobStore::nextRunnable(int freeRanks, int capacity) {
  Statement s = db_.prepare(std::string("SELECT ") + kTaskColumnsOfT +
                            " FROM tasks t JOIN jobs j ON j.id = t.job_id "
                            "WHERE t.state = ?1 AND j.state IN (?1, ?2) AND MIN(t.ranks, ?6) <= ?3 "
                            "AND (t.kind = ?4 OR NOT EXISTS (SELECT 1 FROM tasks r WHERE r.job_id = t.job_id "
                            "AND r.kind = ?4 AND r.state != ?5)) "
                            "ORDER BY j.priority DESC, j.last_served ASC, j.id ASC, t.idx ASC LIMIT 1");
  s.bind(1, int(State::Queued)).bind(2, int(State::Running)).bind(3, freeRanks);
  s.bind(4, int(TaskKind::Render)).bind(5, int(State::Done)).bind(6, capacity);
  if (!s.step()) return std::nullopt;
  return taskOf(s);
}

std::optional<TaskRow> JobStore::nextFollowingAssembly() {
  Statement s = db_.prepare(std::string("SELECT ") + kTaskColumnsOfT +
                            " FROM tasks t JOIN jobs j ON j.id = t.job_id "
                            "WHERE t.state = ?1 AND t.kind = ?2 AND j.state = ?3 AND j.kind = 'video' "
                            "AND (SELECT r.state FROM tasks r WHERE r.job_id = t.job_id AND r.kind = ?4 "
                            "ORDER BY r.idx LIMIT 1) = ?5 "
                            "ORDER BY j.priority DESC, j.id ASC LIMIT 1");
  s.bind(1, int(State::Queued)).bind(2, int(TaskKind::Assemble)).bind(3, int(State::Running));
  s.bind(4, int(TaskKind::Render)).bind(5, int(State::Done));
  if (!s.step()) return std::nullopt;
  return taskOf(s);
}

int JobStore::startAttempt(int64_t job, int index, const std::string& token, double now) {
  Transaction tx(db_);
  Statement t = db_.prepare(
      "UPDATE tasks SET state = ?, attempts = attempts + 1, token = ?, launch_id = '', started_at = ?, done = 0 "
      "WHERE job_id = ? AND idx = ? AND state = ?");
  t.bind(1, int(State::Running)).bind(2, token).bind(3, now).bind(4, job).bind(5, index).bind(6, int(State::Queued));
  t.run();
  if (db_.changes() != 1) throw std::logic_error("task " + std::to_string(job) + "/" + std::to_string(index) + " is not queued");
  Statement a = db_.prepare("SELECT attempts FROM tasks WHERE job_id = ? AND idx = ?");
  a.bind(1, job).bind(2, index);
  a.step();
  const int attempt = int(a.integer(0));
  Statement rec = db_.prepare("INSERT INTO attempts (job_id, idx, attempt, started_at) VALUES (?, ?, ?, ?)");
  rec.bind(1, job).bind(2, index).bind(3, attempt).bind(4, now);
  rec.run();
  Statement j = db_.prepare(
      "UPDATE jobs SET state = ?, started_at = CASE WHEN started_at = 0 THEN ? ELSE started_at END, last_served = ? "
      "WHERE id = ?");
  j.bind(1, int(State::Running)).bind(2, now).bind(3, now).bind(4, job);
  j.run();
  tx.commit();
  return attempt;
}

void JobStore::setLaunchId(int64_t job, int index, const std::string& launchId) {
  Transaction tx(db_);
  Statement t = db_.prepare("UPDATE tasks SET launch_id = ? WHERE job_id = ? AND idx = ?");
  t.bind(1, launchId).bind(2, job).bind(3, index);
  t.run();
  Statement a = db_.prepare(
      "UPDATE attempts SET launch_id = ? WHERE job_id = ? AND idx = ? AND attempt = "
      "(SELECT attempts FROM tasks WHERE job_id = ? AND idx = ?)");
  a.bind(1, launchId).bind(2, job).bind(3, index).bind(4, job).bind(5, index);
  a.run();
  tx.commit();
}

void JobStore::recordProgress(int64_t job, int index, int done, int total) {
  Statement s = db_.prepare("UPDATE tasks SET done = ?, total = CASE WHEN ? > 0 THEN ? ELSE total END "
                            "WHERE job_id = ? AND idx = ? AND state = ?");
  s.bind(1, done).bind(2, total).bind(3, total).bind(4, job).bind(5, index).bind(6, int(State::Running));
  s.run();
}

void JobStore::endAttempt(int64_t job, int index, const std::string& outcome, const std::string& error, double now) {
  Statement a = db_.prepare(
      "UPDATE attempts SET ended_at = ?, outcome = ?, error = ? WHERE job_id = ? AND idx = ? AND ended_at = 0");
  a.bind(1, now).bind(2, outcome).bind(3, error).bind(4, job).bind(5, index);
  a.run();
}

void JobStore::taskDone(int64_t job, int index) {
  Statement s = db_.prepare(
      "UPDATE tasks SET state = ?, done = total, token = '', error = '' WHERE job_id = ? AND idx = ? AND state = ?");
  s.bind(1, int(State::Done)).bind(2, job).bind(3, index).bind(4, int(State::Running));
  s.run();
}

void JobStore::requeueTask(int64_t job, int index, const std::string& error, bool failed) {
  Statement s = db_.prepare(
      "UPDATE tasks SET state = ?, token = '', launch_id = '', done = 0, error = ?, failures = failures + ? "
      "WHERE job_id = ? AND idx = ? AND state = ?");
  s.bind(1, int(State::Queued)).bind(2, error).bind(3, failed ? 1 : 0).bind(4, job).bind(5, index);
  s.bind(6, int(State::Running));
  s.run();
}

std::vector<TaskRow> JobStore::failTask(int64_t job, int index, const std::string& jobError, double now) {
  Transaction tx(db_);
  Statement running = db_.prepare(std::string("SELECT ") + kTaskColumns +
                                  " FROM tasks WHERE job_id = ? AND state = ? AND idx != ?");
  running.bind(1, job).bind(2, int(State::Running)).bind(3, index);
  std::vector<TaskRow> stopped = taskRows(running);
  Statement t = db_.prepare("UPDATE tasks SET state = ?, token = '' WHERE job_id = ? AND idx = ?");
  t.bind(1, int(State::Failed)).bind(2, job).bind(3, index);
  t.run();
  Statement others = db_.prepare("UPDATE tasks SET state = ?, token = '' WHERE job_id = ? AND state IN (?, ?)");
  others.bind(1, int(State::Cancelled)).bind(2, job).bind(3, int(State::Queued)).bind(4, int(State::Running));
  others.run();
  setJobState(job, State::Failed, jobError, now);
  tx.commit();
  return stopped;
}

bool JobStore::allTasksDone(int64_t job) {
  Statement s = db_.prepare("SELECT COUNT(*) FROM tasks WHERE job_id = ? AND state != ?");
  s.bind(1, job).bind(2, int(State::Done));
  s.step();
  return s.integer(0) == 0;
}

bool JobStore::finishJobIfComplete(int64_t job, double now) {
  if (!allTasksDone(job)) return false;
  setJobState(job, State::Done, "", now);
  return true;
}

void JobStore::setResultFiles(int64_t job, const std::vector<ResultFile>& files) {
  Transaction tx(db_);
  Statement del = db_.prepare("DELETE FROM results WHERE job_id = ?");
  del.bind(1, job);
  del.run();
  Statement ins = db_.prepare("INSERT INTO results (job_id, path, size, sha256) VALUES (?, ?, ?, ?)");
  for (const ResultFile& f : files) {
    ins.reset();
    ins.bind(1, job).bind(2, f.path).bind(3, f.size).bind(4, f.sha256);
    ins.run();
  }
  tx.commit();
}

std::vector<JobStore::ResultFile> JobStore::resultFiles(int64_t job) {
  Statement s = db_.prepare("SELECT path, size, sha256 FROM results WHERE job_id = ? ORDER BY path");
  s.bind(1, job);
  std::vector<ResultFile> files;
  while (s.step()) files.push_back({s.text(0), s.integer(1), s.text(2)});
  return files;
}

std::vector<int64_t> JobStore::completeRunningJobs() {
  Statement s = db_.prepare(
      "SELECT id FROM jobs j WHERE state = ? AND NOT EXISTS (SELECT 1 FROM tasks t WHERE t.job_id = j.id AND t.state != ?)");
  s.bind(1, int(State::Running)).bind(2, int(State::Done));
  std::vector<int64_t> ids;
  while (s.step()) ids.push_back(s.integer(0));
  return ids;
}

std::vector<TaskRow> JobStore::cancel(int64_t job, double now) {
  Transaction tx(db_);
  Statement running = db_.prepare(std::string("SELECT ") + kTaskColumns + " FROM tasks WHERE job_id = ? AND state = ?");
  running.bind(1, job).bind(2, int(State::Running));
  std::vector<TaskRow> stopped = taskRows(running);
  Statement t = db_.prepare("UPDATE tasks SET state = ?, token = '' WHERE job_id = ? AND state IN (?, ?)");
  t.bind(1, int(State::Cancelled)).bind(2, job).bind(3, int(State::Queued)).bind(4, int(State::Running));
  t.run();
  Statement j = db_.prepare("UPDATE jobs SET state = ?, finished_at = ? WHERE id = ? AND state IN (?, ?)");
  j.bind(1, int(State::Cancelled)).bind(2, now).bind(3, job).bind(4, int(State::Queued)).bind(5, int(State::Running));
  j.run();
  tx.commit();
  return stopped;
}

void JobStore::setJobState(int64_t job, State state, const std::string& error, double now) {
  Statement s = db_.prepare("UPDATE jobs SET state = ?, error = ?, finished_at = ? WHERE id = ?");
  s.bind(1, int(state)).bind(2, error).bind(3, isFinal(state) ? now : 0.0).bind(4, job);
  s.run();
}

std::string JobStore::setting(const std::string& key, const std::string& fallback) {
  Statement s = db_.prepare("SELECT value FROM settings WHERE key = ?");
  s.bind(1, key);
  return s.step() ? s.text(0) : fallback;
}

void JobStore::setSetting(const std::string& key, const std::string& value) {
  Statement s = db_.prepare("INSERT INTO settings (key, value) VALUES (?, ?) ON CONFLICT(key) DO UPDATE SET value = ?");
  s.bind(1, key).bind(2, value).bind(3, value);
  s.run();
}

}  // namespace scheduler
