#include "scheduler/slurm_launcher.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "scheduler/process_session.h"

namespace scheduler {

namespace {

constexpr double kCommandTimeout = 30;

std::string jobIdOf(const std::string& id) { return id.substr(std::string("slurm:").size()); }

// KEY=VALUE from scontrol's one-line output.
std::string field(const std::string& text, const std::string& key) {
  const size_t at = text.find(" " + key + "=");
  const size_t start = at == std::string::npos ? (text.rfind(key + "=", 0) == 0 ? 0 : std::string::npos) : at + 1;
  if (start == std::string::npos) return "";
  const size_t from = start + key.size() + 1;
  return text.substr(from, text.find_first_of(" \n", from) - from);
}

}  // namespace

std::string shellQuote(const std::string& w) {
  if (!w.empty() && w.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-+=/.,:@%") ==
                        std::string::npos)
    return w;
  std::string q = "'";
  for (char c : w) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

SlurmLauncher::SlurmLauncher(SlurmLauncherOptions options) : options_(std::move(options)) {}

std::string SlurmLauncher::batchScript(const LaunchSpec& spec) const {
  std::ostringstream s;
  s << "#!/bin/bash\n";
  s << "#SBATCH --job-name=" << spec.name << "\n";
  s << "#SBATCH --ntasks=" << (spec.mpi ? spec.ranks : 1) << "\n";
  if (spec.threadsPerRank > 0) s << "#SBATCH --cpus-per-task=" << spec.threadsPerRank << "\n";
  s << "#SBATCH --output=" << spec.logPath << "\n";
  // farm-scheduler retries a task itself, on the nodes that are left.
  s << "#SBATCH --no-requeue\n";
  if (!spec.excludeNodes.empty()) {
    std::string list;
    for (const std::string& n : spec.excludeNodes) list += (list.empty() ? "" : ",") + n;
    s << "#SBATCH --exclude=" << list << "\n";
  }
  if (!spec.workDir.empty()) s << "#SBATCH --chdir=" << spec.workDir << "\n";
  // Slurm's --time is in minutes: rounded up, so the limit is never shorter than asked.
  if (spec.timeLimitSeconds > 0) s << "#SBATCH --time=" << int64_t(std::ceil(spec.timeLimitSeconds / 60)) << "\n";
  s << "# written by farm-scheduler; the task's secret token comes through the environment\n";
  s << "exec";
  if (spec.mpi)
    for (const std::string& w : options_.srun) s << " " << shellQuote(w);
  for (const std::string& w : spec.argv) s << " " << shellQuote(w);
  if (spec.mpi && spec.threadsPerRank > 0) s << " --threads " << spec.threadsPerRank;
  s << "\n";
  return s.str();
}

std::string SlurmLauncher::launch(const LaunchSpec& spec) {
  const std::string script = spec.logPath + ".sbatch";
  {
    std::ofstream out(script);
    out << batchScript(spec);
    if (!out.flush()) throw std::runtime_error("cannot write " + script);
  }
  ::chmod(script.c_str(), 0700);
  std::vector<std::string> cmd = {options_.sbatch, "--parsable"};
  cmd.insert(cmd.end(), options_.sbatchArgs.begin(), options_.sbatchArgs.end());
  cmd.push_back(script);
  const CommandResult r = runCommand(cmd, kCommandTimeout, spec.env);
  std::string id = r.output.substr(0, r.output.find_first_of(";\n"));
  if (r.exitCode != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch refused the task (exit " + std::to_string(r.exitCode) + "): " + r.output);
  return "slurm:" + id;
}

LaunchPoll SlurmLauncher::finalState(const std::string& jobId) {
  const CommandResult r = runCommand({options_.scontrol, "-o", "show", "job", jobId}, kCommandTimeout);
  if (r.exitCode != 0) return {LaunchStatus::Gone, -1, "Slurm no longer knows job " + jobId};
  const std::string state = field(r.output, "JobState"), exit = field(r.output, "ExitCode");
  if (state == "PENDING" || state == "CONFIGURING") return {LaunchStatus::Pending, -1, state};
  if (state == "RUNNING" || state == "COMPLETING" || state == "SUSPENDED") return {LaunchStatus::Running, -1, state};
  // ExitCode=code:signal
  const int code = std::atoi(exit.c_str()), signal = std::atoi(exit.substr(exit.find(':') + 1).c_str());
  return {LaunchStatus::Exited, signal ? 128 + signal : code, state};
}

std::map<std::string, LaunchPoll> SlurmLauncher::poll(const std::vector<std::string>& ids) {
  std::map<std::string, LaunchPoll> out;
  if (ids.empty()) return out;
  std::string list;
  for (const std::string& id : ids) list += (list.empty() ? "" : ",") + jobIdOf(id);
  const CommandResult q = runCommand({options_.squeue, "-h", "-j", list, "-o", "%i %T"}, kCommandTimeout);
  std::map<std::string, std::string> states;
  std::istringstream lines(q.output);
  std::string jobId, state;
  while (lines >> jobId >> state) states[jobId] = state;
  for (const std::string& id : ids) {
    const auto s = states.find(jobIdOf(id));
    if (s == states.end()) {
      out[id] = finalState(jobIdOf(id));  // left the queue: how did it end?
    } else if (s->second == "PENDING" || s->second == "CONFIGURING") {
      out[id] = {LaunchStatus::Pending, -1, s->second};
    } else {
      out[id] = {LaunchStatus::Running, -1, s->second};
    }
  }
  return out;
}

std::vector<std::string> SlurmLauncher::launchesNamed(const std::string& prefix) {
  const CommandResult r = runCommand({options_.squeue, "-h", "-o", "%i %j"}, kCommandTimeout);
  if (r.exitCode != 0) throw std::runtime_error("squeue failed (exit " + std::to_string(r.exitCode) + "): " + r.output);
  std::vector<std::string> ids;
  std::istringstream lines(r.output);
  std::string jobId, name;
  while (lines >> jobId >> name)
    if (name.rfind(prefix, 0) == 0) ids.push_back("slurm:" + jobId);
  return ids;
}

std::vector<std::string> SlurmLauncher::hostnames(const std::string& list) {
  if (list.empty() || list == "(null)") return {};
  if (list.find_first_of("[,") == std::string::npos) return {list};
  const CommandResult h = runCommand({options_.scontrol, "show", "hostnames", list}, kCommandTimeout);
  std::vector<std::string> nodes;
  std::istringstream words(h.output);
  for (std::string n; words >> n;) nodes.push_back(n);
  return nodes;
}

std::vector<std::string> SlurmLauncher::nodesOf(const std::string& id) {
  const CommandResult r = runCommand({options_.scontrol, "-o", "show", "job", jobIdOf(id)}, kCommandTimeout);
  return hostnames(r.exitCode == 0 ? field(r.output, "NodeList") : "");
}

std::map<std::string, int> ranksPerNodeOf(const std::string& detail,
                                          const std::function<std::vector<std::string>(const std::string&)>& hostnames) {
  const int tasks = std::atoi(field(detail, "NumTasks").c_str());
  const int perTask = std::max(1, std::atoi(field(detail, "CPUs/Task").c_str()));
  std::map<std::string, int> out;
  int left = tasks;
  // " Nodes=node[1-2] CPU_IDs=0-1,3 Mem=0 GRES=": the nodes of each detail line and the CPUs Slurm gave the job there.
  for (size_t at = detail.find(" Nodes="); at != std::string::npos && left > 0; at = detail.find(" Nodes=", at + 1)) {
    const size_t from = at + 7, end = detail.find(' ', from);
    const std::string nodes = detail.substr(from, end - from);
    if (end == std::string::npos || detail.compare(end, 9, " CPU_IDs=") != 0) continue;
    const size_t idsFrom = end + 9;
    const std::string ids = detail.substr(idsFrom, detail.find_first_of(" \n", idsFrom) - idsFrom);
    int cpus = 0;
    std::istringstream ranges(ids);
    for (std::string r; std::getline(ranges, r, ',');) {
      const size_t dash = r.find('-');
      cpus += dash == std::string::npos ? 1 : std::atoi(r.c_str() + dash + 1) - std::atoi(r.c_str()) + 1;
    }
    for (const std::string& node : hostnames(nodes)) {
      const int n = std::min(left, cpus / perTask);
      if (n > 0) out[node] += n;
      left -= n;
    }
  }
  return out;
}

std::map<std::string, int> SlurmLauncher::ranksPerNode(const std::string& id) {
  const CommandResult r = runCommand({options_.scontrol, "-d", "-o", "show", "job", jobIdOf(id)}, kCommandTimeout);
  if (r.exitCode != 0) return {};
  return ranksPerNodeOf(r.output, [this](const std::string& list) { return hostnames(list); });
}

namespace {

// sinfo's short state of a node that takes no jobs: down, drained, failing, or
// not responding (a trailing '*').
bool outOfService(const std::string& state) {
  return state.empty() || state.back() == '*' || state.rfind("down", 0) == 0 || state.rfind("drain", 0) == 0 ||
         state.rfind("fail", 0) == 0 || state.rfind("maint", 0) == 0 || state.rfind("unk", 0) == 0;
}

// "NAME STATE [CPUS]" per node from sinfo -N.
std::map<std::string, std::pair<std::string, int>> nodeStates(const std::string& sinfo, const std::string& nodes) {
  std::vector<std::string> cmd = {sinfo, "-h", "-N", "-o", "%N %t %c"};
  if (!nodes.empty()) cmd.insert(cmd.end(), {"-n", nodes});
  const CommandResult r = runCommand(cmd, 30);
  std::map<std::string, std::pair<std::string, int>> states;
  std::istringstream lines(r.output);
  std::string name, state;
  int cpus = 0;
  while (lines >> name >> state >> cpus) states[name] = {state, cpus};
  return states;
}

}  // namespace

std::vector<Launcher::LostNode> SlurmLauncher::lostNodes(const std::string& id, const std::vector<std::string>& nodes,
                                                         const std::string& log) {
  (void)log;
  std::vector<std::string> all = nodes;
  for (const std::string& n : nodesOf(id))
    if (std::find(all.begin(), all.end(), n) == all.end()) all.push_back(n);
  std::string list;
  for (const std::string& n : all) list += (list.empty() ? "" : ",") + n;
  if (list.empty()) return {};
  std::vector<LostNode> lost;
  for (const auto& [node, state] : nodeStates(options_.sinfo, list))
    if (outOfService(state.first)) lost.push_back({node, "Slurm has it " + state.first});
  return lost;
}

std::map<std::string, int> SlurmLauncher::nodeCpus(const std::vector<std::string>& excluded) {
  std::map<std::string, int> out;
  for (const auto& [node, state] : nodeStates(options_.sinfo, ""))
    if (!outOfService(state.first) && std::find(excluded.begin(), excluded.end(), node) == excluded.end())
      out[node] = state.second;
  return out;
}

int SlurmLauncher::capacity(const std::vector<std::string>& excluded) {
  int cpus = 0;
  bool any = false;
  for (const auto& [node, state] : nodeStates(options_.sinfo, "")) {
    any = true;
    if (!outOfService(state.first) && std::find(excluded.begin(), excluded.end(), node) == excluded.end())
      cpus += state.second;
  }
  return any ? cpus : -1;
}

void SlurmLauncher::stop(const std::string& id) { runCommand({options_.scancel, jobIdOf(id)}, kCommandTimeout); }

void SlurmLauncher::kill(const std::string& id) {
  runCommand({options_.scancel, "--signal=KILL", "--full", jobIdOf(id)}, kCommandTimeout);
}

}  // namespace scheduler
