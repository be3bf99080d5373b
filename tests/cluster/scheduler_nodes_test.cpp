// farm-scheduler putting its tasks on the simulated nodes: through Slurm
// (tasks of 4 ranks on 2 nodes) and through mpirun on a host list; the tour,
// a samples job and a still each give the single run's output. Then a lost
// node costs one task: node2 crashes (fail-node) or is cut off (cut-node) in
// the middle of a task, under Slurm and under mpirun; the task is retried on
// the nodes left, never on node2, and the job's video is the single run's,
// frame for frame. The time from the failure to the retry's start is printed
// (goals: 30 s for a crash, 60 s for a partition). Last, warm sessions under
// Slurm on the nodes: a node without room in the memory budget is left out of
// a new session's allocation, and a session's ranks per node are Slurm's record.
#include <gtest/gtest.h>

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <fstream>
#include <functional>
#include <map>
#include <regex>

#include "farm/image/image_io.h"
#include "tests/cluster/cluster.h"
#include "tests/scheduler/front_door_jobs.h"
#include "tests/scheduler/reference_run.h"
#include "tests/scheduler/session_probes.h"
#include "tests/slurm/slurm_cluster.h"

using namespace farmtest;

namespace {

// The single run of a job (mpirun -np 2 on this machine), kept in the
// cluster's scratch folder for the other tests of this run.
fs::path reference(const std::string& xml, const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("reference-" + std::to_string(std::hash<std::string>()(xml)));
  const fs::path out = dir / name;
  if (!fs::exists(out)) {
    fs::create_directories(dir);
    singleRun(dir, xml, name);
  }
  return out;
}

void expectSameVideo(const fs::path& a, const fs::path& b) {
  const auto x = decodedFrames(a), y = decodedFrames(b);
  ASSERT_GT(x.size(), 0u);
  ASSERT_EQ(x.size(), y.size()) << "no frame lost, none twice";
  for (size_t i = 0; i < x.size(); ++i) EXPECT_EQ(x[i].rgb, y[i].rgb) << "frame " << i;
}

void expectSameFolder(const fs::path& a, const fs::path& b) {
  size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(b)) {
    if (!e.is_regular_file()) continue;
    ++files;
    const fs::path rel = fs::relative(e.path(), b);
    EXPECT_EQ(readFile(a / rel), readFile(e.path())) << rel;
  }
  EXPECT_GT(files, 0u);
}

// The scheduler's arguments that put tasks on the nodes: its worker endpoint
// where they reach it, and the launcher's.
std::vector<std::string> onTheNodes(const Cluster& cluster, const std::string& launcher, int ranksPerTask) {
  std::vector<std::string> args = {"--worker-listen", "tcp://" + cluster.headAddress() + ":*", "--ranks", "4",
                                   "--ranks-per-task", std::to_string(ranksPerTask), "--heartbeat", "1"};
  if (launcher == "slurm") {
    args.insert(args.end(), {"--launcher", "slurm"});
  } else {
    std::string mpirun;
    for (const std::string& a : cluster.mpirunArgs()) mpirun += (mpirun.empty() ? "" : " ") + a;
    args.insert(args.end(), {"--hosts", "node1:2,node2:2", "--mpirun-args", mpirun});
  }
  return args;
}

// The tour (3 chunks), a samples job (4 time-step tasks) and a still, all on
// the nodes, against their single runs.
void expectTheSingleRunsOutputs(Farm& farm) {
  const std::string tour = farm.submit(smallVideo(3), {"--chunk", "10"});
  const std::string samples = farm.submit(smallSamples());
  const std::string still = farm.submit(smallImage());
  for (const std::string& id : {tour, samples, still})
    EXPECT_EQ(farm.client({"watch", id}, "alice", 300).exitCode, 0) << farm.status(id) << farm.schedulerLog();
  ASSERT_EQ(farm.client({"fetch", tour, "-o", (farm.dir / "tour.mkv").string()}).exitCode, 0);
  ASSERT_EQ(farm.client({"fetch", samples, "-o", (farm.dir / "samples").string()}).exitCode, 0);
  ASSERT_EQ(farm.client({"fetch", still, "-o", (farm.dir / "still.png").string()}).exitCode, 0);
  expectSameVideo(farm.dir / "tour.mkv", reference(smallVideo(3), "tour.mkv"));
  expectSameFolder(farm.dir / "samples", reference(smallSamples(), "samples"));
  // The still renders on all of a task's ranks together: the one-rank image within rounding.
  EXPECT_LE(maxChannelDifference(farm::readPng((farm.dir / "still.png").string()),
                                 farm::readPng(reference(smallImage(), "still.png").string())),
            1);
}

}  // namespace

TEST(SchedulerAcrossNodes, SlurmRunsTasksOfFourRanksOnTwoNodes) {
  REQUIRE_CLUSTER();
  Farm farm("slurm-nodes", onTheNodes(cluster, "slurm", 4));
  farm.start();
  expectTheSingleRunsOutputs(farm);
  const std::string log = farm.schedulerLog();
  EXPECT_NE(log.find("launched slurm:"), std::string::npos) << log;
  EXPECT_NE(log.find("reports (4 ranks on node1,node2)"), std::string::npos) << "a task on both nodes\n" << log;
}

TEST(SchedulerAcrossNodes, MpirunRunsTasksOnAHostList) {
  REQUIRE_CLUSTER();
  Farm farm("hosts-nodes", onTheNodes(cluster, "local", 2));
  farm.start();
  expectTheSingleRunsOutputs(farm);
  const std::string log = farm.schedulerLog();
  // Two tasks at once, each on a node of its own (its ranks share memory there).
  EXPECT_NE(log.find("rank(s) on node1:2"), std::string::npos) << log;
  EXPECT_NE(log.find("rank(s) on node2:2"), std::string::npos) << log;
  EXPECT_EQ(log.find("is loopback"), std::string::npos) << log;
}

TEST(SchedulerAcrossNodes, ALoopbackWorkerEndpointIsWarnedOf) {
  REQUIRE_CLUSTER();
  Farm farm("loopback-nodes", {"--hosts", "node1:2,node2:2"});
  farm.start();
  farm.stop();
  EXPECT_NE(farm.schedulerLog().find("is loopback, but tasks run on other nodes (--hosts node1:2,node2:2)"),
            std::string::npos)
      << farm.schedulerLog();
}

namespace {

// A video of one task of 4 ranks: about 4 s on an idle machine, 20 s at load 10.
std::string longVideo() { return smallVideo(64, "long-tour", 160, 120); }

// The farm-render processes of one farm's tasks on every node (the nodes' PID
// namespaces are inside this one): those whose command line names the farm's
// folder (a warm session's: the farm's session endpoint, tcp://HEAD:PORT).
// A process's command line, NULs between the words; empty once it has ended.
// Not through a stream: a process that ends between the listing of /proc and
// the read makes read() fail with ESRCH, which libstdc++'s filebuf throws as
// an exception ("basic_filebuf::underflow error reading the file: No such
// process"; seen in a loop of these tests).
std::string commandLineOf(const fs::path& procEntry) {
  std::string text;
  const int fd = ::open((procEntry / "cmdline").c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return text;
  char buffer[4096];
  for (ssize_t n; (n = ::read(fd, buffer, sizeof buffer)) > 0;) text.append(buffer, size_t(n));
  ::close(fd);
  return text;
}

std::vector<pid_t> farmRenders(const std::string& farmDir) {
  std::vector<pid_t> pids;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string cmdline = commandLineOf(e.path());
    const std::string argv0 = cmdline.substr(0, cmdline.find('\0'));
    if (argv0.size() >= 11 && argv0.compare(argv0.size() - 11, 11, "farm-render") == 0 &&
        cmdline.find(farmDir) != std::string::npos)
      pids.push_back(std::stoi(name));
  }
  return pids;
}

void signalAll(const std::vector<pid_t>& pids, int sig) {
  for (pid_t p : pids) kill(p, sig);
}

// What the task's attempts and the nodes' Slurm daemons said (every attempt's
// srun and rank output is in the task's log), for a failure's message.
std::string whatTheAttemptsSaw(const Cluster& cluster, const Farm& farm) {
  std::string text = "--- the task's log (every attempt):\n" + readFile(farm.dir / "out" / "1" / "tasks" / "task-0.log");
  for (const std::string node : {"node1", "node3"}) {
    const std::string log = readFile(cluster.dir / "log" / ("slurmd-" + node + ".log"));
    text += "--- the end of slurmd-" + node + ".log:\n" + log.substr(log.size() > 6000 ? log.size() - 6000 : 0);
  }
  return text;
}

// Submits the long video, waits until its task runs on node1 and node2 and has
// done some frames, then `breakNode2`; the job must finish with the single
// run's frames, its retry never on node2. Returns the seconds from the failure
// to the retry's launch. `sessions`: the task runs in a warm session (under
// Slurm: an allocation of its own), and the retry in a fresh one.
double loseNode2MidTask(const Cluster& cluster, const std::string& launcher, const std::string& how,
                        bool sessions = false) {
  std::vector<std::string> args = onTheNodes(cluster, launcher, 4);
  if (sessions) args.push_back("--sessions");
  Farm farm(launcher + "-" + how + (sessions ? "-sessions" : ""), args);
  farm.start();
  const std::string id = farm.submit(longVideo());
  EXPECT_TRUE(eventually(
      [&] {
        const std::string log = farm.schedulerLog();
        if (log.find("attempt 1: farm-render pid") == std::string::npos ||
            log.find("on node1,node2)") == std::string::npos)
          return false;
        const std::string status = farm.status(id);
        const size_t at = status.find("progress: [");
        return at != std::string::npos && status.find("] 0/") == std::string::npos &&
               status.find("running") != std::string::npos;
      },
      120))
      << farm.status(id) << farm.schedulerLog();
  // Mid-task, whatever the machine's speed: the task's ranks are stopped while
  // node2 breaks, then go on (node1's into the failure).
  std::string sessionEndpoint;
  if (sessions) std::getline(std::ifstream(farm.dir / "out" / "sessions" / "endpoint"), sessionEndpoint);
  const std::vector<pid_t> ranks = farmRenders(sessions ? sessionEndpoint : farm.dir.string());
  signalAll(ranks, SIGSTOP);
  EXPECT_EQ(ranks.size(), 4u) << "the task's 4 ranks run";
  EXPECT_EQ(farm.schedulerLog().find("attempt 1: done"), std::string::npos) << "the task ended before node2 was lost";
  const auto broken = Clock::now();
  cluster.command({how, "node2"});
  signalAll(ranks, SIGCONT);
  // The retry's launch, as soon as the scheduler logs it.
  EXPECT_TRUE(eventually(
      [&] {
        const std::string log = farm.schedulerLog();
        return log.find("attempt 2: launched") != std::string::npos || log.find("job 1 done") != std::string::npos ||
               log.find("job 1 failed") != std::string::npos;
      },
      180))
      << farm.schedulerLog();
  const double toRetry = since(broken);
  const std::string whileRetrying = farm.status(id);
  const Outcome watch = farm.client({"watch", id}, "alice", 300);
  cluster.heal("node2");
  EXPECT_EQ(watch.exitCode, 0) << farm.status(id) << farm.schedulerLog();
  const std::string log = farm.schedulerLog();
  // The lost node is named, the retry runs on the nodes left, never on node2.
  EXPECT_NE(log.find("node node2 lost"), std::string::npos) << log;
  const size_t retry = log.find("attempt 2: launched");
  const std::string retryLine = retry == std::string::npos ? "" : log.substr(retry, log.find('\n', retry) - retry);
  if (launcher == "slurm") {
    EXPECT_NE(retryLine.find("(not on node2: lost)"), std::string::npos) << retryLine;
    const size_t hello = log.find("attempt 2: farm-render pid");
    EXPECT_NE(hello, std::string::npos) << log << whatTheAttemptsSaw(cluster, farm);
    if (hello != std::string::npos) {
      EXPECT_EQ(log.substr(hello, log.find('\n', hello) - hello).find("node2"), std::string::npos) << log;
    }
  } else {
    EXPECT_NE(retryLine.find("on 2 rank(s) on node1:2 (2 of its 4 ranks: nodes were lost)"), std::string::npos)
        << retryLine;
  }
  EXPECT_EQ(log.find("attempt 3:"), std::string::npos) << "one retry\n" << log << whatTheAttemptsSaw(cluster, farm);
  // What a user sees: the task's last error names node2 and the retry.
  EXPECT_NE(whileRetrying.find("node2 lost ("), std::string::npos) << whileRetrying;
  EXPECT_NE(whileRetrying.find("retried on the nodes left"), std::string::npos) << whileRetrying;
  std::printf("%s under %s: %.1f s from the failure to the retry's launch\n%s", how.c_str(), launcher.c_str(), toRetry,
              whileRetrying.c_str());
  if (sessions) {
    EXPECT_EQ(countOf(log, ": started for "), 2u) << "the retry ran in a fresh session\n" << log;
    EXPECT_NE(log.find(": ended during task 1/0#1"), std::string::npos) << log;
  }
  EXPECT_EQ(farm.client({"fetch", id, "-o", (farm.dir / "long.mkv").string()}).exitCode, 0);
  expectSameVideo(farm.dir / "long.mkv", reference(longVideo(), "long.mkv"));
  return toRetry;
}

}  // namespace

TEST(ALostNode, ACrashUnderSlurmCostsOneTask) {
  REQUIRE_CLUSTER();
  EXPECT_LE(loseNode2MidTask(cluster, "slurm", "fail-node"), 30);
}

TEST(ALostNode, ACrashUnderASlurmSessionCostsOneTask) {
  REQUIRE_CLUSTER();
  EXPECT_LE(loseNode2MidTask(cluster, "slurm", "fail-node", true), 30);
}

TEST(ALostNode, APartitionUnderSlurmCostsOneTask) {
  REQUIRE_CLUSTER();
  EXPECT_LE(loseNode2MidTask(cluster, "slurm", "cut-node"), 60);
}

TEST(ALostNode, ACrashUnderMpirunCostsOneTask) {
  REQUIRE_CLUSTER();
  EXPECT_LE(loseNode2MidTask(cluster, "local", "fail-node"), 30);
}

TEST(ALostNode, APartitionUnderMpirunCostsOneTask) {
  REQUIRE_CLUSTER();
  EXPECT_LE(loseNode2MidTask(cluster, "local", "cut-node"), 60);
}

// Warm sessions under Slurm on several nodes: where a node has no room in the
// memory budget for a new session, its allocation is asked for without that
// node (sbatch --exclude), and the session lands on another (Slurm's own
// record says where); and a session's ranks on each node are Slurm's record
// of its allocation (`scontrol -d show job`), not a guess.
namespace {

// The Slurm job of a session once it runs, and its ranks on each node as the
// scheduler learnt them ("session N: runs on node1:1,node2:2 (slurm:ID)").
std::pair<std::string, std::string> placementOf(const Farm& farm, const std::string& session) {
  const std::regex runs("session " + session + ": runs on ([^ ]+) \\(slurm:([0-9]+)\\)");
  std::smatch m;
  eventually(
      [&] {
        const std::string log = farm.schedulerLog();
        return std::regex_search(log, m, runs);
      },
      20);
  return m.empty() ? std::pair<std::string, std::string>{} : std::pair{m[2].str(), m[1].str()};
}

// A 1-CPU batch job on `node` that only holds its CPU, cancelled when the test ends.
struct CpuHolder {
  std::string id;
  CpuHolder(const std::string& node, int cpus) {
    const Outcome r = run({"sbatch", "--parsable", "-J", "volfarm-test-holder", "-w", node, "-n", std::to_string(cpus),
                           "-o", "/dev/null", "--wrap", "sleep 300"}, 20);
    id = r.out.substr(0, r.out.find_first_of(";\n"));
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_TRUE(eventually([&] { return scontrolField(id, "JobState") == "RUNNING"; }, 30)) << "holder on " << node;
  }
  ~CpuHolder() { run({"scancel", id}, 20); }
};

}  // namespace

TEST(SlurmSessionsOnNodes, ANodeWithoutRoomInTheBudgetIsLeftOutOfTheAllocation) {
  REQUIRE_CLUSTER();
  // A new session of one rank is charged 256 MiB (--session-hold) + a rank's start + 32 MiB, about 360 MiB;
  // the idle one after its task of 256^3 what it used, about 200 MiB: not both within 450 MiB on one node.
  std::vector<std::string> args = onTheNodes(cluster, "slurm", 1);
  args.insert(args.end(), {"--sessions", "--session-memory", "450M", "--session-hold", "256M", "--session-idle", "120"});
  Farm farm("slurm-exclude", args);
  farm.start();
  std::string first = smallImage("first");
  first.replace(first.find("resolution=\"24\""), 15, "resolution=\"256\"");
  const std::string a = farm.submit(first, {"--ranks", "1"});
  ASSERT_EQ(farm.client({"watch", a}, "alice", 300).exitCode, 0) << farm.schedulerLog();
  ASSERT_EQ(sessionsStarted(farm).size(), 1u) << farm.schedulerLog();
  const auto [jobA, whereA] = placementOf(farm, sessionsStarted(farm)[0]);
  ASSERT_FALSE(jobA.empty()) << farm.schedulerLog();
  const std::string nodeA = whereA.substr(0, whereA.find(':'));
  // Left to choose, Slurm puts a 1-CPU job beside the idle session (its node has a CPU free).
  const Outcome probe = run({"sbatch", "--test-only", "-n", "1", "-o", "/dev/null", "--wrap", "true"}, 20);
  EXPECT_NE((probe.out + probe.err).find("on nodes " + nodeA), std::string::npos) << probe.out << probe.err;

  const std::string b = farm.submit(smallImage("second"), {"--ranks", "1"});
  ASSERT_EQ(farm.client({"watch", b}, "alice", 300).exitCode, 0) << farm.schedulerLog();
  const auto started = sessionsStarted(farm);
  ASSERT_EQ(started.size(), 2u) << farm.schedulerLog();
  const std::string log = farm.schedulerLog();
  EXPECT_NE(log.find("session " + started[1] + ": started for "), std::string::npos);
  EXPECT_NE(log.find(", not on " + nodeA + ": no room in the memory budget)"), std::string::npos) << log;
  EXPECT_EQ(log.find("evicted"), std::string::npos) << "no session had to end\n" << log;
  // Slurm's record: the allocation left the node out, and runs elsewhere, beside the first, which runs on.
  const auto [jobB, whereB] = placementOf(farm, started[1]);
  ASSERT_FALSE(jobB.empty()) << log;
  EXPECT_EQ(scontrolField(jobB, "ExcNodeList"), nodeA);
  const std::string nodesB = scontrolField(jobB, "NodeList");
  EXPECT_FALSE(nodesB.empty() || nodesB == nodeA) << nodesB;
  EXPECT_EQ(whereB, nodesB + ":1");
  EXPECT_EQ(scontrolField(jobA, "JobState"), "RUNNING") << "the idle session holds its allocation";
}

TEST(SlurmSessionsOnNodes, ASessionsRanksOnEachNodeAreSlurmsRecord) {
  REQUIRE_CLUSTER();
  // One CPU free on node1, two on node2, none on node3: a 3-rank allocation has 1 rank on node1 and
  // 2 on node2 (a block guess from the node list would say 2 and 1).
  const CpuHolder node1("node1", 1), node3("node3", 2);
  Farm farm("slurm-ranks-per-node", [&] {
    std::vector<std::string> args = onTheNodes(cluster, "slurm", 3);
    args.push_back("--sessions");
    return args;
  }());
  farm.start();
  const std::string id = farm.submit(smallImage());
  ASSERT_EQ(farm.client({"watch", id}, "alice", 300).exitCode, 0) << farm.schedulerLog();
  ASSERT_EQ(sessionsStarted(farm).size(), 1u) << farm.schedulerLog();
  const std::string session = sessionsStarted(farm)[0];
  const auto [job, where] = placementOf(farm, session);
  ASSERT_FALSE(job.empty()) << farm.schedulerLog();
  std::printf("scontrol -d -o show job %s:\n%s\n", job.c_str(), run({"scontrol", "-d", "-o", "show", "job", job}, 20).out.c_str());
  EXPECT_EQ(where, "node1:1,node2:2") << farm.schedulerLog();
  // What the ranks themselves say: the node slurmd started each on.
  std::map<std::string, int> ranks;
  for (pid_t p : ranksOf(session)) {
    const std::string env = readProcFile(p, "environ");
    const size_t at = env.find("SLURMD_NODENAME=");
    ASSERT_NE(at, std::string::npos) << "rank " << p;
    ++ranks[env.substr(at + 16, env.find('\0', at) - at - 16)];
  }
  EXPECT_EQ(ranks, (std::map<std::string, int>{{"node1", 1}, {"node2", 2}}));
}
