#include "worker/groups/time_step_cache.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace worker {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A load's error names its step, wherever it is reported.
TimeStepCache::Volume loadStep(const TimeStepCache::Load& load, int step, const farm::Bounds3i& region) {
  try {
    return load(step, region);
  } catch (const std::exception& e) {
    throw std::runtime_error("loading time step " + std::to_string(step) + ": " + e.what());
  }
}

}  // namespace

TimeStepCache::TimeStepCache(Load load, size_t keep) : load_(std::move(load)), keep_(std::max<size_t>(keep, 1)) {}

void TimeStepCache::setKeep(size_t keep) {
  keep_ = std::max<size_t>(keep, 1);
  while (held_.size() > keep_) drop(std::prev(held_.end()));
}

TimeStepCache::~TimeStepCache() {
  if (flight_) flight_->result.wait();  // an error of an unused prefetch does not matter any more
}

std::list<TimeStepCache::Entry>::iterator TimeStepCache::find(int step, const farm::Bounds3i& region) {
  return std::find_if(held_.begin(), held_.end(), [&](const Entry& e) { return e.step == step && e.region == region; });
}

bool TimeStepCache::holds(int step, const farm::Bounds3i& region) const {
  return std::any_of(held_.begin(), held_.end(), [&](const Entry& e) { return e.step == step && e.region == region; });
}

TimeStepCache::Volume TimeStepCache::get(int step, const farm::Bounds3i& region) {
  if (flight_ && flight_->step == step && flight_->region == region) {
    const auto start = Clock::now();
    flight_->result.wait();
    land(secondsSince(start));
  }
  auto it = find(step, region);
  if (it == held_.end()) {
    // One load at a time: an unrelated prefetch lands first (the frame waits
    // for it too). Its error is not this step's: it is dropped here, and
    // reported if a frame asks for its step (which then loads on demand).
    if (flight_) {
      const auto start = Clock::now();
      flight_->result.wait();
      try {
        land(secondsSince(start));
      } catch (const std::exception& e) {
        spdlog::debug("{} (prefetched, not needed now)", e.what());
      }
    }
    // Room first: the step loading counts against `keep` (a frame that still
    // uses a step it dropped keeps it alive through its own handle).
    while (!held_.empty() && held_.size() >= keep_) drop(std::prev(held_.end()));
    ++stats_.loads;
    const auto start = Clock::now();
    Volume v = loadStep(load_, step, region);
    const double s = secondsSince(start);
    stats_.loadSeconds += s;
    stats_.waitSeconds += s;
    insert({step, region, std::move(v), false, true, s, s});
    return held_.front().volume;
  }
  held_.splice(held_.begin(), held_, it);
  Entry& e = held_.front();
  if (e.prefetched && !e.used) {
    e.used = true;
    stats_.hiddenSeconds += std::max(0.0, e.seconds - e.waited);
  }
  return e.volume;
}

void TimeStepCache::prefetch(int step, const farm::Bounds3i& region, const std::vector<int>& inUse) {
  if (flight_ || holds(step, region)) return;
  for (auto it = held_.begin(); it != held_.end();) {
    const auto next = std::next(it);
    if (std::find(inUse.begin(), inUse.end(), it->step) == inUse.end()) drop(it);
    it = next;
  }
  ++stats_.loads;
  ++stats_.prefetched;
  flight_ = Flight{step, region, std::async(std::launch::async, [load = load_, step, region] {
                     // Linux priorities are per thread: this one yields to the render threads.
                     ::setpriority(PRIO_PROCESS, id_t(::syscall(SYS_gettid)), 10);
                     tbb::task_arena arena(tbb::task_arena::automatic, 1, tbb::task_arena::priority::low);
                     Loaded r;
                     const auto start = Clock::now();
                     arena.execute([&] { r.volume = loadStep(load, step, region); });
                     r.seconds = secondsSince(start);
                     return r;
                   })};
}

void TimeStepCache::land(double waitedSeconds) {
  Flight f = std::move(*flight_);
  flight_.reset();
  stats_.waitSeconds += waitedSeconds;
  Loaded r = f.result.get();  // rethrows the load's error
  stats_.loadSeconds += r.seconds;
  insert({f.step, f.region, std::move(r.volume), true, false, r.seconds, waitedSeconds});
}

void TimeStepCache::insert(Entry e) {
  largest_ = std::max(largest_, e.volume ? e.volume->memoryBytes() : 0);
  held_.push_front(std::move(e));
  while (held_.size() > keep_) drop(std::prev(held_.end()));
}

void TimeStepCache::drop(std::list<Entry>::iterator it) {
  if (it->prefetched && !it->used) ++stats_.prefetchUnused;
  held_.erase(it);
}

}  // namespace worker
