// farm-client: the thin client of the farm (docs/scheduler.md). No rendering
// code: it checks a job with farm's parser and talks to farm-scheduler.
//   farm-client submit JOB.xml [--watch] [--fetch OUT]
//   farm-client estimate JOB.xml [--json]   (the accuracy estimate, run on the farm)
//   farm-client list | status ID | watch ID | fetch ID -o OUT | cancel ID
//   farm-client keygen DIR
//   farm-client view DIR|JOB_ID [--port N] [--no-open]   (the explorer page)
#include <CLI/CLI.hpp>
#include <cstdio>

#include "client/client_config.h"
#include "client/commands.h"
#include "client/explorer_location.h"
#include "client/view_server.h"
#include "farm/core/bounded_text.h"
#include "farm/core/version.h"
#include "proto/curve_keys.h"

int main(int argc, char** argv) {
  CLI::App app{"volfarm client: submit jobs to a farm-scheduler, watch them, fetch their results"};
  app.set_version_flag("--version", farm::versionLine("farm-client"));
  app.require_subcommand(1);
  client::ClientConfig config;
  client::addClientOptions(app, config);

  client::SubmitOptions submit;
  bool watchAfter = false, all = false;
  std::string fetchTo, jobId, out, keyDir;
  CLI::App* submitCmd = app.add_subcommand("submit", "check a job XML here, send it, print its id");
  submitCmd->add_option("job", submit.jobFile, "the job XML (docs/job-format.md)")->required();
  submitCmd->add_option("--priority", submit.priority, "higher runs first (default 0)");
  submitCmd->add_option("--chunk", submit.chunk, "frames (or time steps) per task; default: the server's choice");
  submitCmd->add_option("--ranks", submit.ranks, "MPI ranks per task; default: the server's choice");
  submitCmd->add_flag("--watch", watchAfter, "then watch it until it ends");
  submitCmd->add_option("--fetch", fetchTo, "then watch it and fetch its result to this path");
  client::SubmitOptions estimate;
  CLI::App* estimateCmd = app.add_subcommand(
      "estimate", "the job's accuracy estimate, run on the farm: every classification x step x termination with its "
                  "estimated PSNR, seconds and samples (docs/accuracy.md)");
  estimateCmd->add_option("job", estimate.jobFile, "the job XML")->required();
  estimateCmd->add_flag("--json", estimate.estimateJson, "the table as JSON");
  estimateCmd->add_option("--ranks", estimate.ranks, "MPI ranks of the estimate's task (the job's); default: the server's choice");
  estimateCmd->add_option("--priority", estimate.priority, "higher runs first (default 0)");
  CLI::App* listCmd = app.add_subcommand("list", "jobs, newest first");
  listCmd->add_flag("--all", all, "every client's jobs, not only mine");
  CLI::App* statusCmd = app.add_subcommand("status", "a job and its tasks");
  CLI::App* watchCmd = app.add_subcommand("watch", "a progress bar until the job ends (exit code: how it ended)");
  CLI::App* fetchCmd = app.add_subcommand("fetch", "download a done job's result (resumable, checksummed)");
  CLI::App* cancelCmd = app.add_subcommand("cancel", "stop a job: its ranks stop and its outputs go");
  for (CLI::App* c : {statusCmd, watchCmd, fetchCmd, cancelCmd}) c->add_option("id", jobId, "the job id")->required();
  fetchCmd->add_option("-o,--output", out, "where to write it (a file, or a folder for sample sets)")->required();
  CLI::App* keygen = app.add_subcommand("keygen", "write this client's key pair (client.key, client.pub)");
  keygen->add_option("dir", keyDir, "the folder")->required();
  client::ViewOptions view;
  view.pageDir = client::defaultExplorerDir();
  CLI::App* viewCmd = app.add_subcommand("view", "explore a sample set in the browser (docs/explorer.md)");
  viewCmd->add_option("set", view.target, "a sample set's folder, or the id of a samples job to fetch first")->required();
  viewCmd->add_option("--port", view.port, "port on 127.0.0.1 (default: one the system picks)")->check(CLI::Range(0, 65535));
  bool noOpen = false;
  viewCmd->add_flag("--no-open", noOpen, "do not start the browser (print the address only)");
  viewCmd->add_option("--page", view.pageDir, "the explorer page's folder")->capture_default_str();
  viewCmd->add_option("--fetch-to", view.fetchTo, "where a job id's sample set is fetched (default: ./JOB_ID-samples)");
  viewCmd->add_option("--stop-after", view.stopAfter, "stop after this many seconds (tests)");
  CLI11_PARSE(app, argc, argv);
  view.open = !noOpen;

  try {
    if (*keygen) {
      wire::writeKeyPair(keyDir, "client", wire::generateCurveKeyPair());
      std::printf("wrote %s/client.key (secret) and %s/client.pub; give client.pub to the farm's operator, who copies "
                  "it into the server's clients folder as NAME.pub\n",
                  keyDir.c_str(), keyDir.c_str());
      return 0;
    }
    if (*viewCmd) return client::viewSampleSet(config, view);  // exploring works without a farm
    client::Connection connection(config);
    if (*submitCmd) {
      const int rc = client::submitJob(connection, submit, jobId);
      if (rc != client::kExitOk || (!watchAfter && fetchTo.empty())) return rc;
      const int ended = client::watchJob(connection, jobId);
      if (ended != client::kExitOk || fetchTo.empty()) return ended;
      return client::fetchResult(connection, jobId, fetchTo);
    }
    if (*estimateCmd) return client::estimateJob(connection, estimate);
    if (*listCmd) return client::listJobs(connection, all);
    if (*statusCmd) return client::showStatus(connection, jobId);
    if (*watchCmd) return client::watchJob(connection, jobId);
    if (*fetchCmd) return client::fetchResult(connection, jobId, out);
    if (*cancelCmd) return client::cancelJob(connection, jobId);
  } catch (const client::ConnectionError& e) {
    std::fprintf(stderr, "farm-client: error: %s\n", farm::boundedText(e.what()).c_str());
    return client::kExitNoServer;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "farm-client: error: %s\n", farm::boundedText(e.what()).c_str());
    return client::kExitRefused;
  }
  return client::kExitRefused;
}
