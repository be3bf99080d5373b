// farm-client's subcommands, each a function of a connection that returns
// the process exit code (docs/scheduler.md, "farm-client"):
//   0 done / ok, 1 the job failed, 2 refused (bad job, bad request, usage),
//   3 the job was cancelled, 4 no answer from the server.
#pragma once

#include <functional>
#include <string>

#include "client/connection.h"

namespace client {

constexpr int kExitOk = 0, kExitJobFailed = 1, kExitRefused = 2, kExitCancelled = 3, kExitNoServer = 4;

struct SubmitOptions {
  std::string jobFile;
  int priority = 0;
  int chunk = 0;
  int ranks = 0;
  bool estimate = false, estimateJson = false;  // the job's accuracy estimate instead of the job
};

struct SubmitOutcome {
  std::string jobId, error;  // error: farm's parser's or the server's words
  int tasks = 0;
  bool duplicate = false;
};
// Checks the job text with farm's parser and sends it (farm-client view's page submits this way).
SubmitOutcome submitJobXml(Connection& c, const std::string& xml, const std::string& fileName,
                           const std::string& baseDir, const SubmitOptions& options);
// Validates the job with farm's parser first: a bad job never leaves this
// machine. Prints the job id as the last word of its last line.
int submitJob(Connection& c, const SubmitOptions& options, std::string& jobId);
int listJobs(Connection& c, bool all);
int showStatus(Connection& c, const std::string& jobId);
// How following a job ended (followJob).
enum class FollowEnd { Final, Refused, Silent, Stopped };
// Watches a job (the scheduler sends each change as it happens, and its end at
// once): `onEvent` sees every progress event, the final one last, and may
// return false to stop following (Stopped). Refused: the server refused the
// watch or forgot the job; Silent: no word for max(10 s, --timeout), though the
// watch is asked again after 6 quiet seconds (a restarted server). `error`
// says why for both.
FollowEnd followJob(Connection& c, const std::string& jobId, bool preview,
                    const std::function<bool(const volfarm::wire::ProgressEvent&)>& onEvent, std::string& error);
// Draws a progress bar until the job ends; the exit code says how it ended.
// With `previewFile`, keeps that PNG file updated with the job's live preview
// (client/preview_file.h).
int watchJob(Connection& c, const std::string& jobId, const std::string& previewFile = "");
// Writes the result to `out` (a file, or a folder for sample sets), through
// OUT.partial so that a second run resumes where the first stopped; every
// file's SHA-256 is checked.
int fetchResult(Connection& c, const std::string& jobId, const std::string& out, bool quiet = false);
// farm-client estimate JOB.xml: the job's accuracy estimate run as a small
// task on the farm (farm-render --estimate there, on the job's data and the
// server's ranks), printed as its table (or JSON) on stdout; progress on stderr.
int estimateJob(Connection& c, const SubmitOptions& options);
int cancelJob(Connection& c, const std::string& jobId);

// "3:07" / "1:02:03"
std::string clockText(double seconds);
// The progress line of a job ("[####----] 12/50 frames  24%  ETA 0:31  render").
std::string progressLine(const volfarm::wire::JobStatus& job, int width = 30);

}  // namespace client
