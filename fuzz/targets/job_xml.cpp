// The job XML parser (farm/job/job_parser.cpp) on arbitrary bytes: it may
// refuse them with a JobError, never crash, hang or leak. Files are not
// checked (no file system access); the dataset path's ';' items go through
// the time-series gap finder as if they were the files a glob matched.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "farm/core/time_series.h"
#include "farm/job/job_parser.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  farm::ParseOptions options;
  options.checkFiles = false;
  try {
    const farm::JobSpec job = farm::parseJobString(xml, "fuzz.xml", "/nonexistent", options);
    std::vector<std::string> items;
    size_t start = 0;
    while (start <= job.dataset.path.size()) {
      const size_t end = std::min(job.dataset.path.find(';', start), job.dataset.path.size());
      items.push_back(job.dataset.path.substr(start, end - start));
      start = end + 1;
    }
    if (const auto gap = farm::numberingGap(items)) (void)gap->toString();
  } catch (const farm::JobError&) {
  }
  return 0;
}
