// What `farm-render JOB -o OUTPUT` may write to, checked before any rendering
// (docs/job-format.md, "The output"): the extension agrees with the job, the
// folder exists and takes new files, the disk has room for what is known of
// the output's size. Messages name the user's path, never a temporary.
#pragma once

#include <optional>
#include <string>

#include "farm/job/job_spec.h"

namespace farm {

// The image format an output path names by its extension (case-insensitive):
// .png, .jpg/.jpeg, .raw/.rgba; none for any other extension.
std::optional<ImageFormat> imageFormatOfPath(const std::string& path);

// Throws std::runtime_error "output PATH: what is wrong" when `job` cannot be
// written to `output`. Creates nothing (a probe file it makes is removed).
void checkOutput(const JobSpec& job, const std::string& output);

}  // namespace farm
