// The accuracy estimate in words: the table `farm-render --estimate` prints
// and its JSON; an output's own figures are in output_accuracy.h.
#pragma once

#include <cmath>
#include <optional>
#include <string>

#include "farm/accuracy/accuracy_estimate.h"
#include "farm/accuracy/output_accuracy.h"

namespace farm {

// The table: a header of how the estimate went, then one row per candidate
// (classification x step x termination) with its estimated PSNR, 99.9th
// percentile, samples per output and whole-job render seconds; the Pareto
// front and the target's choice marked.
std::string estimateText(const AccuracyTable& table, double jobSeconds = -1);
// The same as JSON (format "volfarm-estimate", version 1).
std::string estimateJson(const AccuracyTable& table, double jobSeconds = -1);

}  // namespace farm
