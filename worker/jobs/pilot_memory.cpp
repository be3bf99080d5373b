#include "worker/jobs/pilot_memory.h"

#include <fstream>
#include <stdexcept>
#include <set>
#include <sstream>

#include "farm/job/dataset_identity.h"

namespace worker {

std::optional<KeptPilotOutcome> PilotMemory::find(const std::string& key) {
  for (auto it = kept_.begin(); it != kept_.end(); ++it)
    if (it->first == key) {
      kept_.splice(kept_.begin(), kept_, it);
      return kept_.front().second;
    }
  return std::nullopt;
}

void PilotMemory::keep(const std::string& key, const KeptPilotOutcome& outcome) {
  for (auto it = kept_.begin(); it != kept_.end(); ++it)
    if (it->first == key) {
      kept_.erase(it);
      break;
    }
  kept_.emplace_front(key, outcome);
  while (kept_.size() > capacity_) kept_.pop_back();
}

std::string pilotKey(const std::vector<std::string>& args, const farm::JobSpec& job, int ranks) {
  // Options with a value that differ between the tasks of one job (task_cli.cpp, render_command.cpp).
  static const std::set<std::string> perTask = {"-o",           "--output",      "--frames",
                                                "--segment",    "--timesteps",   "--report",
                                                "--report-task", "--report-attempt", "--report-server-key",
                                                "--report-interval"};
  std::ostringstream key;
  key << "ranks " << ranks << "\n";
  for (size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    const size_t eq = a.find('=');
    const std::string name = eq == std::string::npos ? a : a.substr(0, eq);
    if (perTask.count(name)) {
      if (eq == std::string::npos) ++i;  // its value is the next argument
      continue;
    }
    if (name == "--no-preview" || name == "--preview") continue;
    key << "arg " << a << "\n";
  }
  std::ifstream in(job.sourceFile, std::ios::binary);
  if (job.sourceFile.empty() || !in) return "";
  std::ostringstream bytes;
  bytes << in.rdbuf();
  key << "job " << job.sourceFile << "\n" << bytes.str() << "\n";
  try {
    key << "dataset " << farm::datasetKey(job.dataset) << "\n" << farm::datasetStamp(job.dataset) << "\n";
  } catch (const std::exception&) {
    return "";  // files the stamp cannot read: nothing to keep under
  }
  return key.str();
}

}  // namespace worker
