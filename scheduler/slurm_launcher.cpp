#include "scheduler/slurm_launcher.h"

#include <sys/stat.h>

#include <fstream>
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
  if (!spec.workDir.empty()) s << "#SBATCH --chdir=" << spec.workDir << "\n";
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

void SlurmLauncher::stop(const std::string& id) { runCommand({options_.scancel, jobIdOf(id)}, kCommandTimeout); }

void SlurmLauncher::kill(const std::string& id) {
  runCommand({options_.scancel, "--signal=KILL", "--full", jobIdOf(id)}, kCommandTimeout);
}

}  // namespace scheduler
