// The soak of the front door with warm sessions (tests/scheduler/farm_soak.h):
// 8 clients submit 500 small jobs over about 5 minutes while a session's rank
// is killed every 10 s on average; prints what ended how, the retries, the
// submit-to-done latency and the scheduler's memory and open files over time.
// Exit code 1 when the soak did not hold (the problems are listed).
//
//   build/release/bench/bench_soak [--clients 8] [--jobs 500] [--seconds 300] [--kill-every 10]
#include <CLI/CLI.hpp>
#include <cstdio>

#include "tests/scheduler/farm_soak.h"

using namespace farmtest;

int main(int argc, char** argv) {
  CLI::App app{"the front door's soak: clients, small jobs and killed sessions, bounded in count and time"};
  SoakOptions o;
  app.add_option("--clients", o.clients, "clients submitting at once");
  app.add_option("--jobs", o.jobs, "jobs in all");
  app.add_option("--seconds", o.seconds, "over which the submits are spread");
  app.add_option("--kill-every", o.killEvery, "mean seconds between kills of a session's rank (0: none)");
  app.add_option("--drain", o.drainSeconds, "seconds after the last submit for the last jobs to end");
  app.add_option("--seed", o.seed, "of the kills");
  CLI11_PARSE(app, argc, argv);
  std::printf("bench_soak: %d clients, %d jobs over %.0f s (every tenth a 8-frame video in 2 chunks, the rest small "
              "images of 2 datasets), a session's rank killed every %.0f s on average; warm sessions, 2 ranks, tasks of "
              "1 rank, --max-attempts 4\n\n", o.clients, o.jobs, o.seconds, o.killEvery);
  const SoakReport r = runSoak("bench-soak", o);
  std::printf("| jobs | done | failed (with a reason) | lost, wrong or run twice | kills | attempts | retries | wall s | "
              "submit to done p50 s | p99 s |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  std::printf("| %d | %d | %d | %zu | %d | %d | %d | %.0f | %.2f | %.2f |\n\n", o.jobs, r.done, r.failed, r.problems.size(),
              r.kills, r.attempts, r.retried, r.wall, r.p50, r.p99);
  std::printf("Sessions (the scheduler's log): %d started, %d evicted, %d times an idle session took another dataset\n\n",
              r.sessionsStarted, r.sessionsEvicted, r.sessionsReused);
  std::printf("The scheduler over the run (resident memory, open files in /proc/PID/fd), each fifth's peak:\n\n"
              "| fifth | from s | RSS MiB | open files |\n|---:|---:|---:|---:|\n");
  const size_t n = r.samples.size();
  for (size_t f = 0; f < 5 && n >= 5; ++f) {
    uint64_t rss = 0;
    int fds = 0;
    for (size_t i = f * n / 5; i < (f + 1) * n / 5; ++i) rss = std::max(rss, r.samples[i].rss), fds = std::max(fds, r.samples[i].fds);
    std::printf("| %zu | %.0f | %.1f | %d |\n", f + 1, r.samples[f * n / 5].at, double(rss) / 1048576, fds);
  }
  if (!r.slowest.id.empty())
    std::printf("\nThe slowest job: %s (%s), %.2f s from its submit at %.1f s to its end.\n", r.slowest.id.c_str(),
                soak::isVideo(r.slowest.variant) ? "a video" : "an image", r.slowest.ended - r.slowest.submitted,
                r.slowest.submitted);
  for (const SoakJob& j : r.jobs)
    if (j.state == "failed") std::printf("\nfailed: job %s: %s", j.id.c_str(), j.error.c_str());
  for (const std::string& p : r.problems) std::printf("\nPROBLEM: %s", p.c_str());
  std::printf("\n%s\n", r.problems.empty() ? "the soak held" : "the soak did NOT hold");
  return r.problems.empty() ? 0 : 1;
}
