// What names a dataset, and what its files are now. A warm session holds a
// dataset's volumes under its key and checks the stamp before every task; the
// scheduler sends a task to a session holding the same key.
#pragma once

#include <string>

#include "farm/job/job_spec.h"

namespace farm {

// Its source, files, grid and generator settings (not the descriptive fields).
std::string datasetKey(const DatasetSpec& dataset);
// Per file: size, inode, modification time (ns), and a content hash for files
// up to 1 MiB (whose rewrite may land in the same mtime tick). "" for a
// generator. Throws std::runtime_error when a file cannot be read.
std::string datasetStamp(const DatasetSpec& dataset);

}  // namespace farm
