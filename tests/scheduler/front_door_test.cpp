// The front door end to end, with real processes on loopback: farm-scheduler
// (CURVE on, fresh keys), farm-client, farm-render under mpirun, farm-assemble.
// Results are compared with a single farm-render run of the same job.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <cmath>
#include <map>
#include <set>

#include "farm/image/image.h"
#include "farm/video/video_probe.h"
#include "farm/video/video_reader.h"
#include "tests/scheduler/farm_harness.h"
#include "tests/scheduler/front_door_jobs.h"
#include "tests/scheduler/reference_run.h"
#include "tests/video/matroska_bytes.h"

using namespace farmtest;

namespace {

fs::path singleRun(Farm& farm, const std::string& xml, const std::string& name) {
  return farmtest::singleRun(farm.dir, xml, name);
}
std::vector<farm::ImageRGB8> frames(const fs::path& video) { return decodedFrames(video); }

double psnr(const farm::ImageRGB8& a, const farm::ImageRGB8& b, bool luma) {
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < a.rgb.size(); i += 3) {
    if (luma) {
      auto y = [](const uint8_t* p) { return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]; };
      sum += std::pow(y(&a.rgb[i]) - y(&b.rgb[i]), 2), ++n;
    } else {
      for (int c = 0; c < 3; ++c) sum += std::pow(double(a.rgb[i + c]) - double(b.rgb[i + c]), 2), ++n;
    }
  }
  return sum > 0 ? 10 * std::log10(255.0 * 255.0 * double(n) / sum) : 99;
}

// Streams, frame count, timing and subtitles of `video` are those of `reference`.
void expectSameStreams(const fs::path& video, const fs::path& reference) {
  const farm::VideoProbe a = farm::probeVideo(video.string()), b = farm::probeVideo(reference.string());
  ASSERT_EQ(a.count(farm::ProbedStream::Kind::Video), 1);
  ASSERT_EQ(a.count(farm::ProbedStream::Kind::Subtitle), 1);
  const farm::ProbedStream &va = *a.first(farm::ProbedStream::Kind::Video), &vb = *b.first(farm::ProbedStream::Kind::Video);
  EXPECT_EQ(va.codec, "h264");
  EXPECT_EQ(va.packets, vb.packets);
  EXPECT_NEAR(va.fps, vb.fps, 1e-6);
  EXPECT_EQ(va.width, vb.width);
  EXPECT_NEAR(a.durationSeconds, b.durationSeconds, 1e-3);
  const auto &sa = a.first(farm::ProbedStream::Kind::Subtitle)->subtitles, &sb = b.first(farm::ProbedStream::Kind::Subtitle)->subtitles;
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i) {
    EXPECT_NEAR(sa[i].start, sb[i].start, 1e-3);
    EXPECT_NEAR(sa[i].end, sb[i].end, 1e-3);
    EXPECT_EQ(sa[i].text, sb[i].text);
  }
}

std::string field(const std::string& status, const std::string& key) {
  const size_t at = status.find(key);
  return at == std::string::npos ? "" : status.substr(at + key.size(), status.find('\n', at) - at - key.size());
}

// Rows of the queue's attempts table: (task, attempt) -> [start, end].
std::map<std::pair<int, int>, std::pair<double, double>> attempts(const fs::path& db, int job) {
  std::map<std::pair<int, int>, std::pair<double, double>> rows;
  sqlite3* h = nullptr;
  sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h, "SELECT idx, attempt, started_at, ended_at FROM attempts WHERE job_id = ?", -1, &s, nullptr);
  sqlite3_bind_int(s, 1, job);
  while (sqlite3_step(s) == SQLITE_ROW)
    rows[{sqlite3_column_int(s, 0), sqlite3_column_int(s, 1)}] = {sqlite3_column_double(s, 2), sqlite3_column_double(s, 3)};
  sqlite3_finalize(s);
  sqlite3_close(h);
  return rows;
}

// Waits until the job has done at least `done` units (status's progress line).
bool progressReaches(Farm& farm, const std::string& id, int done, double seconds) {
  return eventually(
      [&] {
        const std::string p = field(farm.status(id), "progress: ");
        const size_t slash = p.find('/');
        const size_t start = p.rfind(' ', slash);
        return slash != std::string::npos && std::stoi(p.substr(start + 1, slash - start - 1)) >= done;
      },
      seconds);
}

}  // namespace

// Raw segments (the default) and lossless ones (--raw-segments 0, as for a
// job whose raw frames would pass the limit) give the same video.
TEST(FrontDoor, AChunkedVideoIsTheSingleRunsVideo) {
  std::vector<farm::ImageRGB8> single;
  for (const bool raw : {true, false}) {
    Farm farm(raw ? "video" : "video-lossless");
    farm.start(raw ? std::vector<std::string>{"--chunk-frames", "10"}
                   : std::vector<std::string>{"--chunk-frames", "10", "--raw-segments", "0"});
    const fs::path out = farm.dir / "fetched.mkv";
    const std::string job = (farm.dir / "tour.xml").string();
    writeFile(job, smallVideo());
    const Outcome r = farm.client({"submit", job, "--fetch", out.string()});
    ASSERT_EQ(r.exitCode, 0) << r.err << r.out << farm.schedulerLog();
    EXPECT_NE(r.out.find("(4 tasks)"), std::string::npos) << r.out;  // 3 chunks + assembly
    EXPECT_NE(r.err.find("frames"), std::string::npos) << "the progress bar";
    EXPECT_NE(r.err.find("job 1 done"), std::string::npos) << r.err;
    EXPECT_EQ(farm.schedulerLog().find("lossless segment") != std::string::npos, !raw) << farm.schedulerLog();
    const std::string taskLog = readFile(farm.jobFolder("1") / "tasks" / "task-0.log");
    EXPECT_NE(taskLog.find(raw ? "raw yuv420p" : "lossless RGB H.264"), std::string::npos) << taskLog;
    if (raw) {
      const fs::path singleFile = singleRun(farm, smallVideo(), "single.mkv");
      expectSameStreams(out, singleFile);
      single = frames(singleFile);
    }
    // The final encode sees the single run's frames in its order: the same frames, bit for bit.
    const std::vector<farm::ImageRGB8> a = frames(out);
    ASSERT_EQ(a.size(), 30u);
    ASSERT_EQ(a.size(), single.size());
    for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].rgb, single[i].rgb) << "frame " << i << (raw ? " (raw)" : " (lossless)");
    // The segments are gone, the logs stay.
    EXPECT_FALSE(fs::exists(farm.jobFolder("1") / "tasks" / "segment-0000.mkv"));
    EXPECT_TRUE(fs::exists(farm.jobFolder("1") / "tasks" / "task-0.log"));
  }
}

// --assembly-overlap (the default): the final encode starts once the first
// segment is done and takes each one as it comes, beside the later chunks,
// holding no rank; the file is the one an assembly after the last chunk
// writes (--no-assembly-overlap), byte for byte but the random UIDs of Matroska.
TEST(FrontDoor, TheFinalEncodeTakesEachSegmentAsItComesAndWritesTheSameFile) {
  std::map<bool, std::string> bytes;
  for (const bool overlap : {true, false}) {
    Farm farm(overlap ? "overlap" : "no-overlap");
    farm.start({"--chunk-frames", "10", overlap ? "--assembly-overlap" : "--no-assembly-overlap"});
    const fs::path out = farm.dir / "fetched.mkv";
    const std::string job = (farm.dir / "tour.xml").string();
    writeFile(job, smallVideo());
    const Outcome r = farm.client({"submit", job, "--fetch", out.string()});
    ASSERT_EQ(r.exitCode, 0) << r.err << r.out << farm.schedulerLog();
    bytes[overlap] = withoutMatroskaUids(readFile(out));  // every Matroska file has a random one
    const auto a = attempts(farm.dir / "queue.sqlite", 1);
    ASSERT_EQ(a.size(), 4u) << farm.schedulerLog();  // 3 chunks and the assembly, one attempt each
    const double assemblyStart = a.at({3, 1}).first, lastChunkEnd = a.at({2, 1}).second;
    if (overlap) {
      EXPECT_LT(assemblyStart, a.at({1, 1}).second) << "it starts before the second chunk ends\n" << farm.schedulerLog();
      const std::string log = farm.schedulerLog();
      EXPECT_LT(log.find("task 1/3 (assemble ) attempt 1: launched"), log.find("task 1/1 (render 10-19) attempt 1: launched"))
          << "it is launched with the first segment, before the second chunk\n" << log;
      const std::string taskLog = readFile(farm.jobFolder("1") / "tasks" / "task-3.log");
      EXPECT_NE(taskLog.find("waiting for segment 1"), std::string::npos) << taskLog;
      // The file it waited while (the scheduler touches it) goes with the job's end.
      EXPECT_FALSE(fs::exists(farm.jobFolder("1") / "tasks" / "assembly.alive"));
    } else {
      EXPECT_GE(assemblyStart, lastChunkEnd) << farm.schedulerLog();
    }
  }
  EXPECT_EQ(bytes[true].size(), bytes[false].size());
  EXPECT_TRUE(bytes[true] == bytes[false]) << "the overlapped assembly's file differs";
}

TEST(FrontDoor, ConcatenatedSegmentsStayWithinTheVideoTestsBounds) {
  Farm farm("concat");
  farm.start({"--chunk-frames", "10", "--video-assembly", "concat"});
  const fs::path out = farm.dir / "fetched.mkv";
  const std::string job = (farm.dir / "tour.xml").string();
  writeFile(job, smallVideo());
  const Outcome r = farm.client({"submit", job, "--fetch", out.string()});
  ASSERT_EQ(r.exitCode, 0) << r.err << farm.schedulerLog();
  const fs::path single = singleRun(farm, smallVideo(), "single.mkv");
  expectSameStreams(out, single);
  const std::vector<farm::ImageRGB8> a = frames(out), b = frames(single);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    // tests/video/video_job_mpi_test.cpp's bounds (there against a direct render).
    EXPECT_GT(psnr(a[i], b[i], false), 28) << "frame " << i;
    EXPECT_GT(psnr(a[i], b[i], true), 42) << "frame " << i;
  }
}

TEST(FrontDoor, ASamplesJobIsTheSingleRunsFolder) {
  Farm farm("samples");
  farm.start({"--chunk-frames", "1"});
  const fs::path out = farm.dir / "fetched";
  const std::string job = (farm.dir / "samples.xml").string();
  writeFile(job, smallSamples());
  const Outcome r = farm.client({"submit", job, "--fetch", out.string()});
  ASSERT_EQ(r.exitCode, 0) << r.err << farm.schedulerLog();
  EXPECT_NE(r.out.find("(5 tasks)"), std::string::npos) << r.out;  // 4 time steps + merge
  EXPECT_NE(r.err.find("views"), std::string::npos) << r.err;
  const fs::path single = singleRun(farm, smallSamples(), "single");
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(single)) {
    names.insert(e.path().filename().string());
    EXPECT_EQ(readFile(out / e.path().filename()), readFile(e.path())) << e.path().filename();
  }
  EXPECT_TRUE(names.count("manifest.json") && !names.count("manifest.xml"));
  EXPECT_EQ(size_t(std::distance(fs::directory_iterator(out), fs::directory_iterator())), names.size());
}

TEST(FrontDoor, TwoClientsAtOnce) {
  Farm farm("two");
  farm.start({"--chunk-frames", "10"});
  const std::string video = (farm.dir / "tour.xml").string(), still = (farm.dir / "still.xml").string();
  writeFile(video, smallVideo(2));
  writeFile(still, smallImage());
  std::vector<std::string> a = farm.clientArgs("alice"), b = farm.clientArgs("bob");
  a.insert(a.end(), {"submit", video, "--fetch", (farm.dir / "alice.mkv").string()});
  b.insert(b.end(), {"submit", still, "--fetch", (farm.dir / "bob.png").string()});
  Outcome ra, rb;
  std::thread ta([&] { ra = run(a); }), tb([&] { rb = run(b); });
  ta.join();
  tb.join();
  ASSERT_EQ(ra.exitCode, 0) << ra.err << farm.schedulerLog();
  ASSERT_EQ(rb.exitCode, 0) << rb.err << farm.schedulerLog();
  EXPECT_EQ(farm::probeVideo((farm.dir / "alice.mkv").string()).first(farm::ProbedStream::Kind::Video)->packets, 20);
  EXPECT_GT(fs::file_size(farm.dir / "bob.png"), 100u);
  const Outcome list = farm.client({"list", "--all"}, "bob");
  EXPECT_NE(list.out.find("alice"), std::string::npos) << list.out;
  EXPECT_NE(list.out.find("bob"), std::string::npos) << list.out;
  // Each fetches and cancels only its own.
  const std::string aliceJob = lastWord(ra.out.substr(0, ra.out.find('\n')));
  const Outcome steal = farm.client({"fetch", aliceJob, "-o", (farm.dir / "stolen.mkv").string()}, "bob");
  EXPECT_EQ(steal.exitCode, 2);
  EXPECT_NE(steal.err.find("only its owner"), std::string::npos) << steal.err;
}

TEST(FrontDoor, CancelStopsTheRanksAndLeavesNoOutput) {
  Farm farm("cancel");
  farm.start({"--chunk-frames", "100"});  // one long task
  const std::string id = farm.submit(smallVideo(30));  // 300 frames
  ASSERT_TRUE(progressReaches(farm, id, 1, 120)) << farm.status(id) << farm.schedulerLog();
  const fs::path folder = farm.jobFolder(id);
  ASSERT_FALSE(processesMentioning(folder.string()).empty()) << "farm-render runs";
  const Outcome c = farm.client({"cancel", id});
  ASSERT_EQ(c.exitCode, 0) << c.err;
  EXPECT_TRUE(eventually([&] { return processesMentioning(folder.string()).empty(); }, 20))
      << "ranks still running after the cancel";
  EXPECT_TRUE(eventually([&] { return !fs::exists(folder); }, 10)) << "the job's folder is left";
  EXPECT_EQ(field(farm.status(id), "state: "), "cancelled");
  const Outcome w = farm.client({"watch", id});
  EXPECT_EQ(w.exitCode, 3) << w.err;  // 3: cancelled
  const Outcome f = farm.client({"fetch", id, "-o", (farm.dir / "x.mkv").string()});
  EXPECT_EQ(f.exitCode, 2);
  EXPECT_FALSE(fs::exists(farm.dir / "x.mkv"));
}

TEST(FrontDoor, KillingTheSchedulerLosesNothing) {
  Farm farm("restart");
  farm.start({"--chunk-frames", "30"});
  const std::string xml = smallVideo(6, "tour", 128, 96);  // 60 frames: 2 chunks
  const std::string id = farm.submit(xml);
  const std::string queuedToo = farm.submit(smallImage("queued-still"));
  // The first task, caught mid-render and held still (SIGSTOP) over the
  // restart, so that it is certainly running then whatever the machine's speed.
  std::vector<pid_t> task;
  ASSERT_TRUE(eventually(
      [&] {
        task = processesMentioning("--frames 0-29", {farm.jobFolder(id).string()});
        return !task.empty() && farm.schedulerLog().find("task 1/0 attempt 1: farm-render pid") != std::string::npos;
      },
      120))
      << farm.status(id);
  for (pid_t p : task) kill(p, SIGSTOP);
  // A watch that outlives the scheduler: it asks again when the new one is up.
  std::vector<std::string> watchArgs = farm.clientArgs();
  watchArgs.insert(watchArgs.end(), {"watch", id});
  Background watcher(watchArgs, (farm.dir / "watcher.log").string());
  farm.kill9();
  EXPECT_FALSE(processesMentioning(farm.jobFolder(id).string()).empty()) << "the running task outlives the scheduler";
  farm.start({"--chunk-frames", "30"});  // the same port, database and folders
  for (pid_t p : task) kill(p, SIGCONT);
  const fs::path out = farm.dir / "after-restart.mkv";
  const Outcome w = farm.client({"watch", id});
  ASSERT_EQ(w.exitCode, 0) << w.err << farm.schedulerLog();
  ASSERT_EQ(farm.client({"fetch", id, "-o", out.string()}).exitCode, 0);
  ASSERT_EQ(farm.client({"watch", queuedToo}).exitCode, 0) << "the queued job ran after the restart";
  EXPECT_EQ(watcher.wait(60), 0) << readFile(farm.dir / "watcher.log");
  // Nothing duplicated: one job each, every task done, no two attempts of a task at once.
  const Outcome list = farm.client({"list"});
  EXPECT_EQ(std::count(list.out.begin(), list.out.end(), '\n'), 3) << list.out;  // header + 2 jobs
  const auto rows = attempts(farm.dir / "queue.sqlite", std::stoi(id));
  for (const auto& [key, span] : rows)
    for (const auto& [other, otherSpan] : rows)
      if (key.first == other.first && key.second < other.second) {
        EXPECT_LE(span.second, otherSpan.first) << "task " << key.first << " attempts " << key.second << " and " << other.second;
      }
  EXPECT_EQ(rows.size(), 3u) << "the running task was re-attached, not run again";
  EXPECT_NE(farm.schedulerLog().find("task 1/0 attempt 1 was running"), std::string::npos);
  const fs::path single = singleRun(farm, xml, "single.mkv");
  expectSameStreams(out, single);
  const std::vector<farm::ImageRGB8> a = frames(out), b = frames(single);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].rgb, b[i].rgb) << "frame " << i;
}

TEST(FrontDoor, AKilledWorkerRetriesOnlyItsTask) {
  Farm farm("worker-kill");
  farm.start({"--chunk-frames", "10"});
  const std::string id = farm.submit(smallVideo(3, "tour", 128, 96));
  // Task 1 renders frames 10-19: kill one of its ranks mid-task. Its ranks
  // (this farm's: tests beside this one run tasks of frames 10-19 too) are
  // stopped as they are found, so that a loaded machine cannot let the task
  // finish before the kill (it did once).
  std::set<pid_t> ranks;
  ASSERT_TRUE(eventually(
      [&] {
        for (pid_t p : processesMentioning("--frames 10-19", {farm.jobFolder(id).string()}))
          if (readProcFile(p, "comm").rfind("farm-render", 0) == 0 && kill(p, SIGSTOP) == 0)
            ranks.insert(p);
        return ranks.size() == 2;
      },
      120))
      << farm.status(id);
  kill(*ranks.rbegin(), SIGKILL);
  kill(*ranks.begin(), SIGCONT);
  const Outcome w = farm.client({"watch", id});
  ASSERT_EQ(w.exitCode, 0) << w.err << farm.schedulerLog();
  const std::string status = farm.status(id);
  const auto rows = attempts(farm.dir / "queue.sqlite", std::stoi(id));
  EXPECT_EQ(rows.count({1, 2}), 1u) << status;
  for (int task : {0, 2, 3}) EXPECT_EQ(rows.count({task, 2}), 0u) << "task " << task << " ran again\n" << status;
  const fs::path out = farm.dir / "out.mkv";
  ASSERT_EQ(farm.client({"fetch", id, "-o", out.string()}).exitCode, 0);
  EXPECT_EQ(frames(out).size(), 30u);
}

TEST(FrontDoor, ASilentWorkerIsKilledAndRetried) {
  Farm farm("silent");
  farm.start({"--chunk-frames", "100", "--heartbeat", "0.5", "--heartbeat-timeout", "3"});
  const std::string id = farm.submit(smallVideo(2));
  std::vector<pid_t> ranks;
  ASSERT_TRUE(eventually(
      [&] {
        ranks.clear();
        for (pid_t p : processesMentioning(farm.jobFolder(id).string()))
          if (readProcFile(p, "comm").rfind("farm-render", 0) == 0) ranks.push_back(p);
        return ranks.size() == 2 && farm.schedulerLog().find("task 1/0 attempt 1: farm-render pid") != std::string::npos;
      },
      60));
  for (pid_t p : ranks) kill(p, SIGSTOP);  // alive, but silent
  const Outcome w = farm.client({"watch", id});
  ASSERT_EQ(w.exitCode, 0) << w.err << farm.schedulerLog();
  EXPECT_NE(farm.schedulerLog().find("no heartbeat for 3 s"), std::string::npos);
  for (pid_t p : ranks) EXPECT_NE(readProcFile(p, "stat").find(") T"), 0u);
  EXPECT_TRUE(eventually([&] { return processesMentioning("--report-attempt 1 ", {farm.jobFolder(id).string()}).empty(); }, 10))
      << "the stopped attempt's processes are gone";
  EXPECT_EQ(attempts(farm.dir / "queue.sqlite", std::stoi(id)).size(), 2u);
}

TEST(FrontDoor, AJobThatAlwaysFailsEndsWithTheReason) {
  Farm farm("fail", {"--max-attempts", "2"});
  writeFile(farm.dataRoot / "broken.vdb", "this is not a VDB file");
  farm.start();
  const std::string id = farm.submit(R"(<job kind="image" name="broken">
  <dataset source="vdb" path="broken.vdb"/>
  <image width="32" height="32"/>
  <keyframe/>
</job>
)");
  const Outcome w = farm.client({"watch", id});
  EXPECT_EQ(w.exitCode, 1) << w.err;  // 1: failed
  const std::string status = farm.status(id);
  EXPECT_NE(status.find("failed 2 times"), std::string::npos) << status;
  EXPECT_NE(field(status, "state: ").find("failed"), std::string::npos) << status;
}

TEST(FrontDoor, FetchResumesAndChecksEveryFile) {
  Farm farm("fetch", {"--fetch-chunk-bytes", "1024"});
  farm.start();
  const std::string id = farm.submit(smallImage("still", 64));
  ASSERT_EQ(farm.client({"watch", id}).exitCode, 0);
  const fs::path whole = farm.dir / "whole.png";
  ASSERT_EQ(farm.client({"fetch", id, "-o", whole.string()}).exitCode, 0);
  const std::string bytes = readFile(whole);
  ASSERT_GT(bytes.size(), 3000u) << "several chunks";
  // A fetch that stopped halfway resumes from what is there ...
  const fs::path resumed = farm.dir / "resumed.png";
  writeFile(resumed.string() + ".partial", bytes.substr(0, bytes.size() / 2));
  const Outcome r = farm.client({"fetch", id, "-o", resumed.string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(readFile(resumed), bytes);
  EXPECT_FALSE(fs::exists(resumed.string() + ".partial"));
  // ... and what is there is checked: a wrong first half is found out, removed, and the next fetch is whole.
  const fs::path damaged = farm.dir / "damaged.png";
  writeFile(damaged.string() + ".partial", std::string(bytes.size() / 2, 'x'));
  const Outcome bad = farm.client({"fetch", id, "-o", damaged.string()});
  EXPECT_EQ(bad.exitCode, 2);
  EXPECT_NE(bad.err.find("SHA-256 differs"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(damaged));
  ASSERT_EQ(farm.client({"fetch", id, "-o", damaged.string()}).exitCode, 0);
  EXPECT_EQ(readFile(damaged), bytes);
  // Never over an existing file.
  const Outcome again = farm.client({"fetch", id, "-o", whole.string()});
  EXPECT_EQ(again.exitCode, 2);
  EXPECT_NE(again.err.find("exists"), std::string::npos) << again.err;
}
