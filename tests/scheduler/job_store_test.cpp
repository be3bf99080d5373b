// The durable queue: order (priority, then the job served least recently,
// then first in), one job per client request id, attempts and failures,
// cancel, that a reopened database holds what was committed, and the version
// each job was accepted by.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "farm/core/version.h"
#include "scheduler/job_store.h"
#include "scheduler/sqlite_db.h"
#include "tests/scratch_dir.h"

using namespace scheduler;
namespace fs = std::filesystem;

namespace {

NewJob videoJob(const std::string& owner, const std::string& request, int chunks, int priority = 0) {
  NewJob j;
  j.owner = owner;
  j.requestId = request;
  j.name = "job-" + request;
  j.kind = "video";
  j.fileName = "job.xml";
  j.xml = "<job/>";
  j.unit = "frames";
  j.result = j.name + ".mkv";
  j.priority = priority;
  j.total = chunks * 10;
  for (int i = 0; i < chunks; ++i) {
    NewTask t;
    t.first = 10 * i;
    t.last = 10 * i + 9;
    t.total = 10;
    t.ranks = 2;
    t.output = "tasks/segment-" + std::to_string(i) + ".mkv";
    j.tasks.push_back(t);
  }
  NewTask a;
  a.kind = TaskKind::Assemble;
  a.total = j.total;
  a.ranks = 1;
  a.output = j.result;
  j.tasks.push_back(a);
  return j;
}

// Starts and finishes a task as the dispatcher does.
void runToDone(JobStore& s, const TaskRow& t, double now) {
  s.startAttempt(t.job, t.index, "token", now);
  s.endAttempt(t.job, t.index, "done", "", now + 1);
  s.taskDone(t.job, t.index);
}

}  // namespace

TEST(JobStore, AShortJobDoesNotWaitBehindALongVideo) {
  JobStore s(":memory:");
  const int64_t video = s.submit(videoJob("alice", "a", 8), 1).job;
  const TaskRow first = *s.nextRunnable(2);
  EXPECT_EQ(first.job, video);
  EXPECT_EQ(first.index, 0);
  s.startAttempt(first.job, first.index, "t", 2);
  const int64_t small = s.submit(videoJob("bob", "b", 1), 3).job;
  // The video was served last: the small job's task comes next.
  const TaskRow next = *s.nextRunnable(2);
  EXPECT_EQ(next.job, small);
  s.startAttempt(next.job, next.index, "t", 4);
  // Then the video again (served longer ago than the small job).
  EXPECT_EQ(s.nextRunnable(2)->job, video);
  EXPECT_EQ(s.nextRunnable(2)->index, 1);
}

TEST(JobStore, PriorityComesFirstThenFirstInFirstOut) {
  JobStore s(":memory:");
  const int64_t a = s.submit(videoJob("alice", "a", 2), 1).job;
  const int64_t b = s.submit(videoJob("alice", "b", 2), 2).job;
  const int64_t urgent = s.submit(videoJob("alice", "c", 2, 5), 3).job;
  EXPECT_EQ(s.nextRunnable(2)->job, urgent);
  s.startAttempt(urgent, 0, "t", 4);
  s.startAttempt(urgent, 1, "t", 4);
  EXPECT_EQ(s.nextRunnable(2)->job, a);  // the urgent job's assembly waits for its renders
  s.startAttempt(a, 0, "t", 5);
  EXPECT_EQ(s.nextRunnable(2)->job, b);
}

TEST(JobStore, TasksNeedFreeRanksAndAssemblyWaitsForAllRenders) {
  JobStore s(":memory:");
  const int64_t j = s.submit(videoJob("alice", "a", 2), 1).job;
  EXPECT_FALSE(s.nextRunnable(1));  // render tasks need 2 ranks
  runToDone(s, *s.nextRunnable(2), 2);
  const TaskRow second = *s.nextRunnable(2);
  EXPECT_EQ(second.index, 1);
  s.startAttempt(j, 1, "t", 3);
  EXPECT_FALSE(s.nextRunnable(2)) << "the assemble task must wait for task 1";
  s.endAttempt(j, 1, "done", "", 4);
  s.taskDone(j, 1);
  const TaskRow assemble = *s.nextRunnable(1);
  EXPECT_EQ(assemble.kind, TaskKind::Assemble);
  runToDone(s, assemble, 5);
  EXPECT_TRUE(s.finishJobIfComplete(j, 6));
  EXPECT_EQ(s.job(j)->state, State::Done);
}

// --assembly-overlap: a video's final encode may start once its first segment
// is done, while the others render; not before, and never twice.
TEST(JobStore, AVideosAssemblyFollowsOnceItsFirstSegmentIsDone) {
  JobStore s(":memory:");
  const int64_t j = s.submit(videoJob("alice", "a", 3), 1).job;
  EXPECT_FALSE(s.nextFollowingAssembly()) << "queued job";
  s.startAttempt(j, 0, "t", 2);
  EXPECT_FALSE(s.nextFollowingAssembly()) << "its first segment is not done";
  s.startAttempt(j, 1, "t", 2);
  s.endAttempt(j, 1, "done", "", 3);
  s.taskDone(j, 1);
  EXPECT_FALSE(s.nextFollowingAssembly()) << "the second segment is done, the first is not";
  s.endAttempt(j, 0, "done", "", 4);
  s.taskDone(j, 0);
  const std::optional<TaskRow> a = s.nextFollowingAssembly();
  ASSERT_TRUE(a);
  EXPECT_EQ(a->kind, TaskKind::Assemble);
  EXPECT_EQ(a->index, 3);
  s.startAttempt(j, 3, "t", 5);
  EXPECT_FALSE(s.nextFollowingAssembly()) << "it runs already";
  NewJob samples = videoJob("alice", "b", 2);
  samples.kind = "samples";
  const int64_t k = s.submit(samples, 6).job;
  runToDone(s, *s.task(k, 0), 7);
  EXPECT_FALSE(s.nextFollowingAssembly()) << "a sample set's merge waits for all its parts";
}

TEST(JobStore, ARetriedSubmitIsOneJob) {
  JobStore s(":memory:");
  const Submitted first = s.submit(videoJob("alice", "req-1", 2), 1);
  const Submitted again = s.submit(videoJob("alice", "req-1", 2), 2);
  EXPECT_FALSE(first.duplicate);
  EXPECT_TRUE(again.duplicate);
  EXPECT_EQ(first.job, again.job);
  EXPECT_EQ(s.jobs("").size(), 1u);
  EXPECT_EQ(*s.jobOfRequest("alice", "req-1"), first.job);
  // Another client's request id is its own.
  EXPECT_FALSE(s.submit(videoJob("bob", "req-1", 2), 3).duplicate);
}

TEST(JobStore, FailuresCountAttemptsAndFailTheJob) {
  JobStore s(":memory:");
  const int64_t j = s.submit(videoJob("alice", "a", 3), 1).job;
  EXPECT_EQ(s.startAttempt(j, 1, "t1", 2), 1);
  s.endAttempt(j, 1, "failed", "boom", 3);
  s.requeueTask(j, 1, "boom", true);
  EXPECT_EQ(s.task(j, 1)->failures, 1);
  EXPECT_EQ(s.startAttempt(j, 1, "t2", 4), 2);
  s.endAttempt(j, 1, "lost", "scheduler restart", 5);
  s.requeueTask(j, 1, "scheduler restart", false);  // not the task's fault
  EXPECT_EQ(s.task(j, 1)->failures, 1);
  EXPECT_EQ(s.task(j, 1)->attempts, 2);
  s.startAttempt(j, 0, "t", 6);
  const std::vector<TaskRow> stopped = s.failTask(j, 2, "task 2 failed 3 times", 7);
  ASSERT_EQ(stopped.size(), 1u);  // task 0 was running: to be stopped
  EXPECT_EQ(stopped[0].index, 0);
  EXPECT_EQ(s.job(j)->state, State::Failed);
  EXPECT_EQ(s.job(j)->error, "task 2 failed 3 times");
  EXPECT_EQ(s.task(j, 1)->state, State::Cancelled);
  EXPECT_FALSE(s.nextRunnable(8));
}

TEST(JobStore, CancelReturnsTheRunningTasks) {
  JobStore s(":memory:");
  const int64_t j = s.submit(videoJob("alice", "a", 3), 1).job;
  s.startAttempt(j, 0, "t", 2);
  const std::vector<TaskRow> running = s.cancel(j, 3);
  ASSERT_EQ(running.size(), 1u);
  EXPECT_EQ(running[0].token, "t");
  EXPECT_EQ(s.job(j)->state, State::Cancelled);
  for (const TaskRow& t : s.tasks(j)) EXPECT_EQ(t.state, State::Cancelled);
  EXPECT_TRUE(s.cancel(j, 4).empty());
}

TEST(JobStore, AReopenedQueueHoldsWhatWasCommitted) {
  const fs::path db = fs::temp_directory_path() / ("volfarm-store-" + std::to_string(::getpid()) + ".sqlite");
  fs::remove(db);
  int64_t j = 0;
  {
    JobStore s(db.string());
    j = s.submit(videoJob("alice", "a", 2), 1).job;
    s.startAttempt(j, 0, "secret", 2);
    s.setLaunchId(j, 0, "local:123:456");
    s.setSetting("worker_endpoint", "tcp://127.0.0.1:4000");
  }
  JobStore s(db.string());
  const std::vector<TaskRow> running = s.runningTasks();
  ASSERT_EQ(running.size(), 1u);
  EXPECT_EQ(running[0].launchId, "local:123:456");
  EXPECT_EQ(running[0].token, "secret");
  EXPECT_EQ(s.task(j, 1)->state, State::Queued);
  EXPECT_EQ(s.setting("worker_endpoint"), "tcp://127.0.0.1:4000");
  fs::remove(db);
  fs::remove(db.string() + "-wal");
  fs::remove(db.string() + "-shm");
}

// A job row records the version of the farm-scheduler that accepted it; a
// queue written before that column existed opens, its jobs with no version.
TEST(JobStore, AJobRecordsTheVersionThatAcceptedIt) {
  JobStore s(":memory:");
  const int64_t j = s.submit(videoJob("alice", "a", 1), 1).job;
  EXPECT_EQ(s.job(j)->volfarmVersion, farm::versionString());
  EXPECT_NE(s.job(j)->volfarmVersion.find(farm::projectVersion()), std::string::npos);
}

TEST(JobStore, AQueueFromBeforeVersionsOpensWithItsJobs) {
  const fs::path db = farmtest::scratchFolder("old-queue") / "queue.sqlite";
  {
    Database old(db.string());  // the jobs table as it was before volfarm_version
    old.exec("CREATE TABLE jobs (id INTEGER PRIMARY KEY AUTOINCREMENT, owner TEXT NOT NULL, request_id TEXT NOT NULL,"
             " name TEXT NOT NULL, kind TEXT NOT NULL, file_name TEXT NOT NULL, xml TEXT NOT NULL, unit TEXT NOT NULL,"
             " result TEXT NOT NULL, priority INTEGER NOT NULL, total INTEGER NOT NULL, state INTEGER NOT NULL,"
             " error TEXT NOT NULL DEFAULT '', submitted_at REAL NOT NULL, started_at REAL NOT NULL DEFAULT 0,"
             " finished_at REAL NOT NULL DEFAULT 0, last_served REAL NOT NULL DEFAULT 0, UNIQUE (owner, request_id))");
    old.exec("INSERT INTO jobs (owner, request_id, name, kind, file_name, xml, unit, result, priority, total, state,"
             " submitted_at) VALUES ('bob', 'r', 'old', 'image', 'job.xml', '<job/>', 'images', 'old.png', 0, 1, 2, 1)");
  }
  JobStore s(db.string());
  ASSERT_TRUE(s.job(1));
  EXPECT_EQ(s.job(1)->name, "old");
  EXPECT_EQ(s.job(1)->volfarmVersion, "");
  const int64_t j = s.submit(videoJob("alice", "a", 1), 2).job;
  EXPECT_EQ(s.job(j)->volfarmVersion, farm::versionString());
}

// A Transaction inside another is a savepoint: what it commits stands or falls with the outer one.
TEST(JobStore, ANestedTransactionCommitsWithTheOuterOne) {
  const fs::path file = farmtest::scratchFolder("nested-transactions") / "t.sqlite";
  Database db(file.string());
  db.exec("CREATE TABLE t (v INTEGER)");
  const auto count = [&] {
    Statement s = db.prepare("SELECT COUNT(*) FROM t");
    s.step();
    return s.integer(0);
  };
  {
    Transaction outer(db);
    db.exec("INSERT INTO t VALUES (1)");
    {
      Transaction inner(db);
      db.exec("INSERT INTO t VALUES (2)");
      inner.commit();
    }
    {
      Transaction rolledBack(db);  // not committed: only its own row goes
      db.exec("INSERT INTO t VALUES (3)");
    }
    EXPECT_EQ(count(), 2);
  }  // the outer one rolls back: the inner one's row goes with it
  EXPECT_EQ(count(), 0);
  {
    Transaction outer(db);
    {
      Transaction inner(db);
      db.exec("INSERT INTO t VALUES (4)");
      inner.commit();
    }
    outer.commit();
  }
  EXPECT_EQ(count(), 1);
  Transaction next(db);  // the depth is back at the outermost: BEGIN again works
  next.commit();
}
