#include "worker/jobs/pilot_memory.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "farm/io/file_bytes.h"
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

std::string pilotKey(const std::vector<std::string>& args, const farm::JobSpec& job, int ranks,
                     const std::vector<OptionName>& perTask) {
  std::ostringstream key;
  key << "ranks " << ranks << "\n";
  for (size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    const size_t eq = a.find('=');
    const std::string name = eq == std::string::npos ? a : a.substr(0, eq);
    const auto task = std::find_if(perTask.begin(), perTask.end(), [&](const OptionName& o) { return o.name == name; });
    if (task != perTask.end()) {
      if (task->takesValue && eq == std::string::npos) ++i;  // its value is the next argument
      continue;
    }
    key << "arg " << a << "\n";
  }
  if (job.sourceFile.empty()) return "";
  try {
    const std::vector<unsigned char> bytes = farm::readFileBytes(job.sourceFile);
    key << "job " << job.sourceFile << "\n" << std::string(bytes.begin(), bytes.end()) << "\n";
    key << "dataset " << farm::datasetKey(job.dataset) << "\n" << farm::datasetStamp(job.dataset) << "\n";
  } catch (const std::exception&) {
    return "";  // a job file or files the stamp cannot read: nothing to keep under
  }
  return key.str();
}

}  // namespace worker
