#include "scheduler/local_launcher.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <stdexcept>

#include "scheduler/process_session.h"

namespace scheduler {

namespace {

struct LocalId {
  pid_t pid = 0;
  uint64_t start = 0;
};

LocalId parseId(const std::string& id) {
  LocalId l;
  if (std::sscanf(id.c_str(), "local:%d:%" SCNu64, &l.pid, &l.start) != 2)
    throw std::invalid_argument("not a local launch: " + id);
  return l;
}

}  // namespace

LocalLauncher::LocalLauncher(LocalLauncherOptions options) : options_(std::move(options)) {}

std::vector<std::string> LocalLauncher::commandLine(const LaunchSpec& spec) const {
  std::vector<std::string> cmd;
  if (spec.mpi) {
    cmd.push_back(options_.mpirun);
    cmd.insert(cmd.end(), options_.mpirunArgs.begin(), options_.mpirunArgs.end());
    if (!spec.hosts.empty()) cmd.insert(cmd.end(), {"--host", spec.hosts});
    cmd.insert(cmd.end(), {"-np", std::to_string(spec.ranks)});
  }
  cmd.insert(cmd.end(), spec.argv.begin(), spec.argv.end());
  if (spec.mpi && spec.threadsPerRank > 0) cmd.insert(cmd.end(), {"--threads", std::to_string(spec.threadsPerRank)});
  return cmd;
}

std::string LocalLauncher::launch(const LaunchSpec& spec) {
  SpawnRequest r;
  r.argv = commandLine(spec);
  r.env = spec.env;
  // OpenMPI refuses root without both; more ranks than cores is allowed.
  r.env.insert(r.env.end(), {{"OMPI_ALLOW_RUN_AS_ROOT", "1"},
                             {"OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1"},
                             {"OMPI_MCA_rmaps_base_oversubscribe", "1"}});
  r.logPath = spec.logPath;
  r.workDir = spec.workDir;
  const pid_t pid = spawnSession(r);
  const uint64_t start = processStartTime(pid);
  return "local:" + std::to_string(pid) + ":" + std::to_string(start);
}

LaunchPoll LocalLauncher::pollOne(const std::string& id) {
  const LocalId l = parseId(id);
  int status = 0;
  const pid_t r = waitpid(l.pid, &status, WNOHANG);
  if (r == l.pid) exited_[l.pid] = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  const bool leaderAlive = r == 0 || (r < 0 && processStartTime(l.pid) == l.start && l.start != 0);
  if (leaderAlive) return {LaunchStatus::Running, -1, ""};
  // The leader is gone; ranks it left behind (an abnormal end) go too.
  const std::vector<pid_t> rest = sessionMembers(l.pid);
  if (!rest.empty()) {
    for (pid_t p : rest) ::kill(p, SIGKILL);
    return {LaunchStatus::Running, -1, "ending the processes it left"};
  }
  const auto e = exited_.find(l.pid);
  if (e == exited_.end()) return {LaunchStatus::Gone, -1, "not a child of this scheduler"};
  return {LaunchStatus::Exited, e->second, ""};
}

std::map<std::string, LaunchPoll> LocalLauncher::poll(const std::vector<std::string>& ids) {
  std::map<std::string, LaunchPoll> out;
  for (const std::string& id : ids) out[id] = pollOne(id);
  return out;
}

std::string rshAgentOf(const std::vector<std::string>& args) {
  for (size_t i = 0; i + 2 < args.size(); ++i)
    if ((args[i] == "--mca" || args[i] == "-mca") && args[i + 1] == "plm_rsh_agent") return args[i + 2];
  return "";
}

std::vector<Launcher::LostNode> LocalLauncher::lostNodes(const std::string& id, const std::vector<std::string>& nodes,
                                                         const std::string& log) {
  (void)id;
  std::vector<LostNode> lost;
  const auto add = [&](const std::string& node, const std::string& why) {
    for (const LostNode& l : lost)
      if (l.node == node) return;
    lost.push_back({node, why});
  };
  // ORTE names the node whose daemon it lost (a crash or a silent link).
  static const std::string kMark = "Remote daemon: ";
  for (size_t at = log.find(kMark); at != std::string::npos; at = log.find(kMark, at + 1)) {
    const size_t on = log.find(" on node ", at), end = log.find_first_of("\r\n", at);
    if (on == std::string::npos || on > end) continue;
    const std::string node = log.substr(on + 9, end - on - 9);
    if (std::find(nodes.begin(), nodes.end(), node) != nodes.end()) add(node, "mpirun lost its daemon there");
  }
  // What the agent that starts the daemons cannot reach now is gone too.
  const std::string agent = rshAgentOf(options_.mpirunArgs);
  if (!agent.empty())
    for (const std::string& node : nodes)
      if (runCommand({agent, node, "true"}, 5).exitCode != 0) add(node, "it does not answer mpirun's agent");
  return lost;
}

void LocalLauncher::stop(const std::string& id) {
  const LocalId l = parseId(id);
  // mpirun passes SIGTERM on to its ranks and ends.
  if (processStartTime(l.pid) == l.start) ::kill(l.pid, SIGTERM);
}

void LocalLauncher::kill(const std::string& id) {
  const LocalId l = parseId(id);
  if (processStartTime(l.pid) == l.start) ::kill(l.pid, SIGKILL);  // also before its setsid
  signalSession(l.pid, SIGKILL);
}

}  // namespace scheduler
