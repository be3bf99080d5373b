// A small SVG line plot for the benchmark reports: cost (log x) against
// quality (y), one polyline per series, each point optionally labelled, and
// the Pareto front over all points marked (no other point is both cheaper and
// better). Plain SVG 1.1 that browsers and GitHub show; no plotting library.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/bench_measure.h"
#include "farm/core/atomic_file.h"

namespace bench {

struct PlotPoint {
  double x, y;
  std::string label;  // drawn beside the point; empty: none
};

struct PlotSeries {
  std::string name;
  std::vector<PlotPoint> points;
};

struct SvgPlot {
  std::string title, xLabel, yLabel;
  bool logX = true;
  bool logY = false;
  bool higherIsBetter = true;  // y is a quality (PSNR); false: y is an error
  bool markParetoFront = true;  // mark the Pareto front (cost against quality plots)
  std::vector<PlotSeries> series;

  void write(const std::string& path) const;
};

namespace svg_detail {

inline std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '&') o += "&amp;";
    else if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

inline std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

inline std::string tickText(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// Ticks at 1, 2, 5 x 10^k within [lo, hi] (log axis) or at a round step (linear).
inline std::vector<double> ticks(double lo, double hi, bool log) {
  std::vector<double> t;
  if (log) {
    for (int e = int(std::floor(std::log10(lo))) - 1; e <= int(std::ceil(std::log10(hi))); ++e)
      for (double m : {1.0, 2.0, 5.0}) {
        const double v = m * std::pow(10.0, e);
        if (v >= lo * 0.999 && v <= hi * 1.001) t.push_back(v);
      }
    return t;
  }
  const double raw = (hi - lo) / 6.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) t.push_back(v);
  return t;
}

}  // namespace svg_detail

inline void SvgPlot::write(const std::string& path) const {
  using namespace svg_detail;
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                  "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
  const double W = 900, H = 560, left = 80, right = 250, top = 50, bottom = 60;
  const double pw = W - left - right, ph = H - top - bottom;

  // Finite points only (an error of 0 has an infinite PSNR: it is listed in the table instead).
  std::vector<double> xs, ys;
  for (const PlotSeries& s : series)
    for (const PlotPoint& p : s.points)
      if (std::isfinite(p.x) && std::isfinite(p.y) && (!logX || p.x > 0) && (!logY || p.y > 0)) {
        xs.push_back(p.x);
        ys.push_back(p.y);
      }
  if (xs.empty()) throw std::runtime_error("plot " + path + ": no finite points");
  double x0 = *std::min_element(xs.begin(), xs.end()), x1 = *std::max_element(xs.begin(), xs.end());
  double y0 = *std::min_element(ys.begin(), ys.end()), y1 = *std::max_element(ys.begin(), ys.end());
  if (logX) {
    x0 /= 1.25, x1 *= 1.25;
  } else {
    const double pad = x1 > x0 ? 0.06 * (x1 - x0) : 1;
    x0 -= pad, x1 += pad;
  }
  if (logY) {
    y0 /= 1.4, y1 *= 1.4;
  } else {
    const double ypad = y1 > y0 ? 0.08 * (y1 - y0) : 1;
    y0 -= ypad, y1 += ypad;
  }
  const auto X = [&](double x) {
    return left + pw * (logX ? (std::log(x) - std::log(x0)) / (std::log(x1) - std::log(x0)) : (x - x0) / (x1 - x0));
  };
  const auto Y = [&](double y) {
    return top + ph * (1 - (logY ? (std::log(y) - std::log(y0)) / (std::log(y1) - std::log(y0)) : (y - y0) / (y1 - y0)));
  };

  farm::AtomicFile file(path);
  {
    std::ofstream o(file.tempPath());
    o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W
      << ' ' << H << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      << "<text x=\"" << W / 2 << "\" y=\"24\" text-anchor=\"middle\" font-size=\"15\">" << escape(title)
      << "</text>\n";
    for (double t : ticks(x0, x1, logX))
      o << "<line x1=\"" << num(X(t)) << "\" y1=\"" << top << "\" x2=\"" << num(X(t)) << "\" y2=\"" << top + ph
        << "\" stroke=\"#e4e4e4\"/>\n<text x=\"" << num(X(t)) << "\" y=\"" << top + ph + 16
        << "\" text-anchor=\"middle\">" << tickText(t) << "</text>\n";
    for (double t : ticks(y0, y1, logY))
      o << "<line x1=\"" << left << "\" y1=\"" << num(Y(t)) << "\" x2=\"" << left + pw << "\" y2=\"" << num(Y(t))
        << "\" stroke=\"#e4e4e4\"/>\n<text x=\"" << left - 6 << "\" y=\"" << num(Y(t) + 4)
        << "\" text-anchor=\"end\">" << tickText(t) << "</text>\n";
    o << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
      << "\" fill=\"none\" stroke=\"#333\"/>\n"
      << "<text x=\"" << left + pw / 2 << "\" y=\"" << H - 18 << "\" text-anchor=\"middle\">" << escape(xLabel)
      << "</text>\n"
      << "<text transform=\"translate(20," << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
      << escape(yLabel) << "</text>\n";

    // The Pareto front, under the series: a grey band through its points.
    std::vector<double> cost, err;
    if (markParetoFront) {
      std::vector<const PlotPoint*> all;
      for (const PlotSeries& s : series)
        for (const PlotPoint& p : s.points)
          if (std::isfinite(p.x) && std::isfinite(p.y) && (!logX || p.x > 0)) {
            all.push_back(&p);
            cost.push_back(p.x);
            err.push_back(higherIsBetter ? -p.y : p.y);
          }
      const std::vector<size_t> front = paretoFront(cost, err);
      o << "<polyline fill=\"none\" stroke=\"#bbbbbb\" stroke-width=\"9\" stroke-linejoin=\"round\" "
           "stroke-linecap=\"round\" opacity=\"0.7\" points=\"";
      for (size_t i : front) o << num(X(all[i]->x)) << ',' << num(Y(all[i]->y)) << ' ';
      o << "\"/>\n";
      for (size_t i : front)
        o << "<circle cx=\"" << num(X(all[i]->x)) << "\" cy=\"" << num(Y(all[i]->y))
          << "\" r=\"8\" fill=\"none\" stroke=\"#000\" stroke-width=\"1.2\"/>\n";
    }

    double ly = top + 8;
    for (size_t si = 0; si < series.size(); ++si) {
      const PlotSeries& s = series[si];
      const char* c = colours[si % (sizeof colours / sizeof *colours)];
      o << "<polyline fill=\"none\" stroke=\"" << c << "\" stroke-width=\"2\" points=\"";
      for (const PlotPoint& p : s.points)
        if (std::isfinite(p.x) && std::isfinite(p.y) && (!logX || p.x > 0) && (!logY || p.y > 0))
          o << num(X(p.x)) << ',' << num(Y(p.y)) << ' ';
      o << "\"/>\n";
      for (const PlotPoint& p : s.points) {
        if (!(std::isfinite(p.x) && std::isfinite(p.y) && (!logX || p.x > 0) && (!logY || p.y > 0))) continue;
        o << "<circle cx=\"" << num(X(p.x)) << "\" cy=\"" << num(Y(p.y)) << "\" r=\"4\" fill=\"" << c << "\"/>\n";
        if (!p.label.empty())
          o << "<text x=\"" << num(X(p.x) + 6) << "\" y=\"" << num(Y(p.y) - 6) << "\" fill=\"" << c
            << "\" font-size=\"10\">" << escape(p.label) << "</text>\n";
      }
      o << "<line x1=\"" << left + pw + 14 << "\" y1=\"" << ly << "\" x2=\"" << left + pw + 38 << "\" y2=\"" << ly
        << "\" stroke=\"" << c << "\" stroke-width=\"2\"/>\n<circle cx=\"" << left + pw + 26 << "\" cy=\"" << ly
        << "\" r=\"4\" fill=\"" << c << "\"/>\n<text x=\"" << left + pw + 44 << "\" y=\"" << ly + 4 << "\">"
        << escape(s.name) << "</text>\n";
      ly += 20;
    }
    if (markParetoFront)
      o << "<line x1=\"" << left + pw + 14 << "\" y1=\"" << ly << "\" x2=\"" << left + pw + 38 << "\" y2=\"" << ly
        << "\" stroke=\"#bbbbbb\" stroke-width=\"9\" opacity=\"0.7\"/>\n<circle cx=\"" << left + pw + 26 << "\" cy=\""
        << ly << "\" r=\"8\" fill=\"none\" stroke=\"#000\"/>\n<text x=\"" << left + pw + 44 << "\" y=\"" << ly + 4
        << "\">Pareto front</text>\n";
    o << "</svg>\n";
    if (!o) throw std::runtime_error("cannot write " + file.tempPath());
  }
  file.commit();
}

}  // namespace bench
