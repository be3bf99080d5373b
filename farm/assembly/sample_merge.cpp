#include "farm/assembly/sample_merge.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "farm/samples/manifest.h"

namespace farm {

namespace fs = std::filesystem;

namespace {

// The manifest without its time steps: what every part must share.
std::string withoutTimesteps(SampleManifest m) {
  m.timesteps.clear();
  for (ManifestRing& r : m.rings) r.files.clear();
  return manifestJson(m);
}

void linkOrCopy(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::create_hard_link(from, to, ec);
  if (ec) fs::copy_file(from, to);
}

}  // namespace

SampleMergeResult mergeSampleSets(const std::vector<std::string>& parts, const std::string& output) {
  if (parts.empty()) throw std::runtime_error("no sample sets to merge");
  std::vector<SampleManifest> manifests;
  for (const std::string& p : parts) manifests.push_back(readManifest(p));
  SampleManifest merged = manifests.front();
  const std::string common = withoutTimesteps(merged);
  merged.timesteps.clear();
  for (ManifestRing& r : merged.rings) r.files.clear();
  // Time step -> (part, slot), in step order.
  std::map<int, std::pair<size_t, int>> steps;
  for (size_t i = 0; i < manifests.size(); ++i) {
    if (withoutTimesteps(manifests[i]) != common)
      throw std::runtime_error(parts[i] + ": its manifest differs from " + parts[0] +
                               "'s in more than the time steps: not parts of one job");
    for (size_t slot = 0; slot < manifests[i].timesteps.size(); ++slot) {
      const int t = manifests[i].timesteps[slot];
      if (!steps.emplace(t, std::make_pair(i, int(slot))).second)
        throw std::runtime_error("time step " + std::to_string(t) + " is in " + parts[steps[t].first] + " and in " +
                                 parts[i]);
    }
  }

  const fs::path out = fs::absolute(output);
  std::error_code ec;
  if (fs::exists(out, ec) && !(fs::is_directory(out, ec) && fs::is_empty(out, ec)))
    throw std::runtime_error(out.string() + " exists and is not an empty folder");
  const fs::path staging = out.parent_path() / ("." + out.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(staging);
  fs::create_directories(staging);
  SampleMergeResult result;
  try {
    for (const auto& [t, where] : steps) {
      const auto& [part, slot] = where;
      merged.timesteps.push_back(t);
      for (size_t r = 0; r < merged.rings.size(); ++r) {
        const ManifestFiles& files = manifests[part].rings[r].files.at(size_t(slot));
        for (const std::string& name : files.allFiles()) {
          linkOrCopy(fs::path(parts[part]) / name, staging / name);
          ++result.files;
        }
        merged.rings[r].files.push_back(files);
      }
    }
    writeManifest(staging.string(), merged);
    if (fs::exists(out)) fs::remove(out);  // an empty folder
    fs::rename(staging, out);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  result.timesteps = int(steps.size());
  return result;
}

}  // namespace farm
