// Timing and error measures shared by the accuracy benchmarks (bench_renderer,
// bench_accuracy): renders through the public ray caster, so a faster
// renderer shows up here unchanged.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_report.h"
#include "farm/image/image.h"
#include "farm/render/raycaster.h"

namespace bench {

inline double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Timed {
  farm::PartialImage image;
  farm::RenderStats stats;  // of one frame
  double median = 0, min = 0;
  double cpuMedian = 0;  // process CPU seconds per render (all threads): less disturbed by a loaded machine
  int renders = 0;  // timed renders behind the median
};

// Renders `repeats` times, or fewer (but once) when `budget` seconds are spent (a slow
// row's run-to-run noise is small against its time; this bounds a bench's
// runtime). The transfer table is the caller's, baked outside the clock.
inline Timed timeRender(const farm::FrameVolume& frame, const farm::Camera& camera, const farm::TransferTable& table,
                        const farm::RenderSettings& s, int repeats,
                        double budget = std::numeric_limits<double>::infinity(), const farm::FrameEffects& fx = {}) {
  Timed out;
  std::vector<double> times, cpu;
  double spent = 0;
  for (int i = 0; i < repeats && (i == 0 || spent < budget); ++i) {  // at least one
    farm::RenderStats st;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpuSeconds();
    farm::PartialImage img = farm::render(frame, camera, table, s, st, fx);
    cpu.push_back(cpuSeconds() - c0);
    times.push_back(secondsSince(t0));
    spent += times.back();
    if (i == 0) {
      out.image = std::move(img);
      out.stats = st;
    }
  }
  out.median = median(times);
  out.cpuMedian = median(cpu);
  out.min = *std::min_element(times.begin(), times.end());
  out.renders = int(times.size());
  return out;
}

// RMSE of the final RGB over black (= the premultiplied colour), in [0, 1]
// units, over every pixel of the frame; float, before 8-bit quantisation.
inline double rmse(const farm::PartialImage& a, const farm::PartialImage& b) {
  double sum = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const farm::RGBA p = a.get(x, y), q = b.get(x, y);
      const double dr = p.r - q.r, dg = p.g - q.g, db = p.b - q.b;
      sum += dr * dr + dg * dg + db * db;
    }
  return std::sqrt(sum / (3.0 * double(a.width()) * double(a.height())));
}

// The same over 8-bit frames, in [0, 1] units.
inline double rmse(const farm::ImageRGB8& a, const farm::ImageRGB8& b) {
  double sum = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    const double d = (double(a.rgb[i]) - double(b.rgb[i])) / 255.0;
    sum += d * d;
  }
  return a.rgb.empty() ? 0 : std::sqrt(sum / double(a.rgb.size()));
}

inline double psnr(double e) { return e > 0 ? 20.0 * std::log10(1.0 / e) : std::numeric_limits<double>::infinity(); }

inline const char* name(farm::Interpolation i) {
  return i == farm::Interpolation::Trilinear ? "trilinear" : "nearest";
}
inline const char* name(farm::Classification c) {
  return c == farm::Classification::PreIntegrated ? "preintegrated" : "point";
}

inline std::string terminationName(float et) {
  if (et >= 1.0f) return "off";
  std::ostringstream s;
  s << et;
  return s.str();
}

// Indices of the points no other point beats in both cost and error (lower
// cost, lower error): the Pareto front, in order of cost.
inline std::vector<size_t> paretoFront(const std::vector<double>& cost, const std::vector<double>& error) {
  std::vector<size_t> order(cost.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return cost[a] != cost[b] ? cost[a] < cost[b] : error[a] < error[b];
  });
  std::vector<size_t> front;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i : order)
    if (error[i] < best) {
      front.push_back(i);
      best = error[i];
    }
  return front;
}

}  // namespace bench
