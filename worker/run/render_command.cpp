#include "worker/run/render_command.h"

#include <mpi.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <tbb/global_control.h>

#include "farm/core/bounded_text.h"
#include "farm/core/version.h"
#include "farm/io/dataset_source.h"
#include "farm/job/job_parser.h"
#include "farm/job/scene_check.h"
#include "farm/render/raycaster_simd.h"
#include "worker/compositing/node_layout.h"
#include "worker/jobs/job_estimate.h"
#include "worker/jobs/job_runner.h"
#include "worker/run/task_cli.h"

namespace worker {

std::optional<int> parseCommandLine(CLI::App& app, const std::vector<std::string>& args, int rank) {
  try {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    app.parse(int(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    return rank == 0 ? app.exit(e) : (e.get_exit_code() ? 2 : 0);
  }
  return std::nullopt;
}

int runRenderCommand(const std::vector<std::string>& args, const VolumeProvider& volumes, PilotMemory* pilots) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  CLI::App app{"volfarm batch renderer: renders an image, video or sample-image job"};
  app.set_version_flag("--version", farm::versionLine("farm-render"));
  std::string jobPath, output, logLevel = "info", compositing, balance, marcher;
  int threads = 0, groupSize = -1, radixK = 0;
  bool float16 = false, noPrefetch = false, estimate = false, json = false;
  uint64_t memoryPerRank = 0;
  app.add_option("job", jobPath, "job XML (docs/job-format.md)")->required();
  app.add_option("-o,--output", output,
                 "output: image file, video file, or folder for sample images (with --estimate: the table's file, "
                 "default stdout)");
  app.add_flag("--estimate", estimate,
               "print the accuracy estimate of the job (classification x step x termination: estimated PSNR, "
               "seconds, samples) instead of rendering it");
  app.add_flag("--json", json, "with --estimate: the table as JSON");
  app.add_option("--threads", threads, "render threads per rank (default: all cores)");
  app.add_option("--log-level", logLevel, "trace|debug|info|warn|error|off");
  app.add_option("--compositing", compositing, "sort-last compositing strategy (overrides the job)")
      ->check(CLI::IsMember(farm::compositingByName()));
  app.add_option("--radix-k", radixK, "k of radix-k (overrides the job)");
  app.add_option("--group-size", groupSize, "ranks per render group (0: automatic; overrides the job)");
  app.add_flag("--float16", float16, "send partial images as float16");
  app.add_flag("--no-prefetch", noPrefetch, "load each time step when a frame needs it, not ahead (overrides the job)");
  app.add_option("--memory-per-rank", memoryPerRank,
                 "memory a rank may use, e.g. 4G or 512M (default: the node's MemAvailable over its ranks)")
      ->transform(CLI::AsSizeValue(false));
  worker::TaskCli task;
  worker::addTaskOptions(app, task);
  bool serve = false;  // farm_render_main.cpp takes --serve before this parse; here for --help
  app.add_flag("--serve", serve,
               "run as a warm session of farm-scheduler: keep the ranks and loaded time steps, take task after task "
               "(--session-endpoint, --session-id, --session-server-key; docs/scheduler.md, \"Warm sessions\")");
  app.add_option("--balance", balance, "data-parallel boxes split per view, or fixed (overrides the job)")
      ->check(CLI::IsMember(farm::balanceByName()));
  app.add_option("--marcher", marcher,
                 "scalar|SSE4|AVX2|AVX3: the inner loop's width (default: the best this CPU runs; scalar is the "
                 "reference, one ray at a time)")
      ->check(CLI::IsMember({"scalar", "SSE4", "AVX2", "AVX3"}));
  if (const auto code = parseCommandLine(app, args, rank)) return *code;
  if (output.empty() && !estimate) {
    if (rank == 0) std::fprintf(stderr, "farm-render: error: -o OUT is required (or --estimate)\n");
    return 2;
  }
  if (json && !estimate) {
    if (rank == 0) std::fprintf(stderr, "farm-render: error: --json goes with --estimate\n");
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(logLevel));
  spdlog::set_pattern(rank == 0 ? "[%H:%M:%S.%e] [%^%l%$] %v" : "[%H:%M:%S.%e] [%^%l%$] [rank " + std::to_string(rank) + "] %v");
  std::unique_ptr<tbb::global_control> threadLimit;
  if (threads > 0) threadLimit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));

  farm::JobSpec job;
  worker::TaskOptions taskOptions;
  try {
    job = farm::parseJobFile(jobPath, worker::parseOptionsOf(task));
    taskOptions = worker::applyTaskOptions(task, job);
    if (!marcher.empty()) job.marcher = marcher, farm::simd::marcherOf(marcher);  // refused here when this CPU has not got it
    // What the parser cannot check of a scene without the dataset's value range and geometry.
    if (job.dataset.source == farm::DatasetSource::Vdb && farm::sceneNeedsVolumeCheck(job))
      farm::checkScene(job, (volumes ? volumes(job.dataset) : farm::makeVolumeSource(job.dataset))->info());
    // Shadows darken what is lit: shaded volume samples and surfaces. Say so when there is neither.
    if (rank == 0 && job.scene.shadows && job.effects.shading == farm::Shading::None && !job.scene.hasSurfaces())
      spdlog::warn("{}:{}: <shadows> have nothing to fall on: the volume is not shaded (<effects shading=\"phong\"/>) "
                   "and the scene has no surfaces", job.sourceFile, job.scene.shadows->line);
  } catch (const std::exception& e) {
    // Every rank parses the same file, so every rank refuses it alike: no abort needed.
    if (rank == 0) std::fprintf(stderr, "farm-render: error: %s\n", farm::boundedText(e.what()).c_str());
    return 2;
  }
  if (!compositing.empty()) job.compositing = farm::compositingByName().at(compositing), job.compositingLine = 0;
  if (radixK > 0) job.radixK = radixK;
  if (groupSize >= 0) job.groupSize = groupSize;
  if (float16) job.float16Wire = true;
  if (noPrefetch) job.dataset.prefetch = false;
  if (memoryPerRank > 0) job.memoryPerRank = memoryPerRank;
  if (rank == 0)
    for (const std::string& w : job.warnings) spdlog::warn("{}", w);
  if (!balance.empty()) job.balance = farm::balanceByName().at(balance);

  const double start = MPI_Wtime();
  // The scheduler learns which nodes the task's ranks are on (collective; every rank has --report or none).
  std::vector<std::string> nodes;
  int ranks = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  if (!task.report.empty()) {
    const worker::NodeLayout layout(MPI_COMM_WORLD);
    for (int n = 0; n < layout.nodes(); ++n) nodes.push_back(layout.nodeName(n));
  }
  taskOptions.volumes = volumes;
  if (pilots) taskOptions.pilots = {pilots, worker::pilotKey(args, job, ranks, worker::perTaskOptions())};
  auto reporter = rank == 0 ? worker::startReporting(task, taskOptions, ranks, nodes) : nullptr;
  std::string accuracy;  // the job's estimated error, for the scheduler
  taskOptions.accuracy = [&accuracy](const std::string& tag) { accuracy = tag; };
  const int rc = estimate ? worker::runEstimateOrAbort(job, output, json) : worker::runJobOrAbort(job, output, taskOptions);
  if (reporter) worker::finishReporting(*reporter, rc, output, MPI_Wtime() - start, accuracy);
  return rc;
}

}  // namespace worker
