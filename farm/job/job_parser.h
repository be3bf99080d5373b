// Job XML -> JobSpec, strictly: unknown elements or attributes, values out of
// range and missing files are refused with the file, the line and the problem.
// The format is docs/job-format.md (schema: docs/job.xsd).
#pragma once

#include <stdexcept>
#include <string>

#include "farm/job/job_spec.h"

namespace farm {

class JobError : public std::runtime_error {
 public:
  JobError(std::string file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string message_;
};

struct ParseOptions {
  // Check that dataset files exist (off for a client that only forwards the job).
  bool checkFiles = true;
  // When set (a server's data root): dataset paths resolve against it instead
  // of the job's folder, and absolute paths, '..' and files that resolve
  // outside it (through symlinks) are refused (farm/core/path_confinement.h).
  std::string dataRoot;
};

// Relative dataset paths are relative to the job file's folder.
JobSpec parseJobFile(const std::string& path, const ParseOptions& options = {});
// `name` stands for the file in error messages; relative paths resolve against baseDir.
JobSpec parseJobString(const std::string& xml, const std::string& name, const std::string& baseDir,
                       const ParseOptions& options = {});

}  // namespace farm
