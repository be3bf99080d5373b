// One farm-render command line, run on all ranks of MPI_COMM_WORLD: parse it
// as farm-render does, render the job, write its output, report to the
// scheduler when asked. A cold launch runs one (farm_render_main.cpp); a warm
// session (worker/serve/) runs one per task, with the volumes it holds, so a
// task writes what a cold launch of the same command writes.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "worker/jobs/job_preflight.h"
#include "worker/jobs/pilot_memory.h"

namespace worker {

// `args[0]` is the program name. Returns the exit code (0, 2 for a job
// refused before rendering); MPI stays initialised. `volumes`: where the
// job's volume comes from (empty: farm::makeVolumeSource).
// `pilots`: a warm session's memory of its jobs' accuracy pilots (pilot_memory.h).
int runRenderCommand(const std::vector<std::string>& args, const VolumeProvider& volumes = {},
                     PilotMemory* pilots = nullptr);

// Parses `args` (args[0]: the program) into `app` on every rank; the exit code
// when the run ends here (--help, --version: 0; a bad option: 2, printed by rank 0).
std::optional<int> parseCommandLine(CLI::App& app, const std::vector<std::string>& args, int rank);

}  // namespace worker
