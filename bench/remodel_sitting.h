// The scaling model run again on a sitting's raw output (bench_compositing
// --remodel FILE, the stdout of bench/compositing_on_nodes.sh): every row's
// measured time against what the model says now, from the inputs that run
// measured and printed (the link, the rings, the row's own ping-pong). So a
// change of the model is checked on every sitting already recorded, before
// measuring again.
#pragma once

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "bench/compositing_scene.h"
#include "bench/scaling_model.h"

namespace bench {

namespace remodel {

// The number after `key` in `line` (0 where absent).
inline double after(const std::string& line, const std::string& key) {
  const size_t at = line.find(key);
  return at == std::string::npos ? 0 : std::atof(line.c_str() + at + key.size());
}

// "node1:2,node2:2": each node's ranks, ranks numbered node by node (mpirun's by-slot mapping).
inline std::vector<std::vector<int>> ranksOnHosts(const std::string& hosts) {
  std::vector<std::vector<int>> ranksOn;
  std::stringstream list(hosts);
  int next = 0;
  for (std::string slot; std::getline(list, slot, ',');) {
    const int n = std::atoi(slot.c_str() + slot.find(':') + 1);
    ranksOn.emplace_back();
    for (int i = 0; i < n; ++i) ranksOn.back().push_back(next++);
  }
  return ranksOn;
}

}  // namespace remodel

// Prints every row with the file's model and the model now, and how many of
// each link and layout are within 25 % of the measured time; `markdown`: the
// rows as docs/scaling.md's table (the model now), then the counts.
inline void remodelSitting(const std::string& path, bool markdown = false, bool twoWayUnderLimit = false) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error("cannot read " + path);
  SimulatedRun run;
  std::string link, hosts;
  struct Count {
    int rows = 0, within = 0, withinBefore = 0;
    double lo = 1e9, hi = 0;
  };
  std::map<std::string, Count> counts;  // by link and layout, in the order met
  std::vector<std::string> groups;
  bool spreadColumn = false;  // sittings of several rounds: the slowest round over the fastest
  bool besideColumns = false; // and, from the sixth, the two-way ping-pong and the cores' rates beside each row
  bool ringColumns = false;   // and, from the seventh, the rings and the rates within the nodes beside each row
  if (markdown)
    std::printf("| link | nodes × ranks | frame | strategy | ms/frame | ping-pong bound ms | ratio | model ms | "
                "model / measured | rounds' spread |\n| --- | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  else
    std::printf("%s\n%-8s %-7s %-10s %-32s %9s %9s %6s %9s %6s\n", path.c_str(), "link", "layout", "size", "strategy",
                "measured", "file ms", "/meas", "now ms", "/meas");
  for (std::string line; std::getline(file, line);) {
    if (line.rfind("=== link: ", 0) == 0) {
      link = line.substr(10, line.find(';') - 10);
      if (link.rfind("bare", 0) == 0) link = "bare";
      const size_t h = line.find("hosts ") + 6;
      hosts = line.substr(h, line.find(' ', h) - h);
      run = SimulatedRun{};
      run.twoWayMeasuredUnderLimit = twoWayUnderLimit;
      run.ranksOn = remodel::ranksOnHosts(hosts);
      run.order = benchOrder(run.ranksOn);
      run.start.linksShareCores = run.ranksOn.size() > 1;
    } else if (line.find(" cores here)") != std::string::npos) {
      run.start.sharedCores = int(remodel::after(line, "copies; "));
    } else if (line.rfind("model inputs: ", 0) == 0) {
      run.start.latencySeconds = remodel::after(line, "latency ") * 1e-6;
      run.start.linkBytesPerSecond = remodel::after(line, "bandwidth ") * 1e9;
      run.start.overSecondsPerPixel = remodel::after(line, "over ") * 1e-9;
      run.start.copyBytesPerSecond = remodel::after(line, "copy ") * 1e9;
      run.start.coresPerNode = int(remodel::after(line, "GB/s a core, "));
    } else if (line.rfind("links limited to ", 0) == 0) {
      run.linkLimit = parseBitRate(line.substr(17, line.find(':') - 17)) / 8;
      run.start.linkLimited = line.find("the link sets the pace") != std::string::npos;
    } else if (line.rfind("every rank copying at once: ", 0) == 0) {
      run.start.nodeMemoryBytesPerSecond = remodel::after(line, "a node's share ") * 1e9;
    } else if (line.rfind("within a node: one flow ", 0) == 0) {
      run.start.localFlowBytesPerSecond = remodel::after(line, "one flow ") * 1e9;
      run.start.localExchangeBytesPerSecond = remodel::after(line, "at once ") * 1e9;
    } else if (line.rfind("a ring of all ranks", 0) == 0) {
      run.exchangeAll = remodel::after(line, "reaches ") * 1e9;
      run.exchangeLeaders = remodel::after(line, "of the node leaders ") * 1e9;
    } else if (line.rfind("size ", 0) == 0) {
      spreadColumn = line.find(" spread ") != std::string::npos;
      besideColumns = line.find(" pp both ") != std::string::npos;
      ringColumns = line.find(" ring ") != std::string::npos;
    } else if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0])) && line.find('x') < 6) {
      // size P strategy... wire ms pp-out ratio MB-out pp-in ratio pp-cores ratio model /meas ...
      std::istringstream words(line);
      std::string size, word, strategy, wire;
      int p = 0;
      words >> size >> p;
      while (words >> word && word != "float32" && word != "float16") strategy += (strategy.empty() ? "" : " ") + word;
      wire = word;
      double ms = 0, ppOut = 0, ratio = 0, mbOut = 0, ppIn = 0, ratioIn = 0, ppCores = 0, ratioCores = 0, fileModel = 0;
      words >> ms >> ppOut >> ratio >> mbOut >> ppIn >> ratioIn >> ppCores >> ratioCores >> fileModel;
      double fileRatio = 0, messages = 0, planRounds = 0, spread = 0;
      if (spreadColumn) words >> fileRatio >> messages >> planRounds >> spread;
      double mbBoth = 0, ppBoth = 0, overNs = 0, copyGBs = 0;
      if (besideColumns) words >> mbBoth >> ppBoth >> overNs >> copyGBs;
      double ringGBs = 0, nearGBs = 0, nearRingGBs = 0, nodeCopyGBs = 0;
      if (ringColumns) words >> ringGBs >> nearGBs >> nearRingGBs >> nodeCopyGBs;
      SimulatedRow row;
      row.ringBytesPerSecond = ringGBs * 1e9;
      row.localFlowBytesPerSecond = nearGBs * 1e9;
      row.localExchangeBytesPerSecond = nearRingGBs * 1e9;
      row.nodeMemoryBytesPerSecond = nodeCopyGBs * 1e9;
      row.exchangeBytes = mbBoth * 1e6;
      row.ppBothSeconds = ppBoth * 1e-3;
      row.overSecondsPerPixel = overNs * 1e-9;
      row.copyBytesPerSecond = copyGBs * 1e9;
      std::sscanf(size.c_str(), "%dx%d", &row.width, &row.height);
      row.float16 = wire == "float16";
      row.maxBytes = mbOut * 1e6;
      row.ppOutSeconds = ppOut * 1e-3;
      // "radix-k k=4", "auto->...", "binary-swap", "direct-send", "shared-memory", "shared in place"
      row.strategy = strategy.rfind("auto", 0) == 0 ? "auto" : strategy.substr(0, strategy.find(' '));
      if (strategy == "shared in place") row.strategy = "shared-memory", row.partialsInWindow = true;
      if (row.strategy == "radix-k") row.radixK = std::atoi(strategy.c_str() + strategy.find("k=") + 2);
      const double now = simulatedRowSeconds(run, row) * 1e3;
      const std::string layout = std::to_string(run.ranksOn.size()) + "x" + std::to_string(run.ranksOn.front().size());
      const std::string group = link + " " + layout;
      if (!counts.count(group)) groups.push_back(group);
      Count& c = counts[group];
      const double r = now / ms;
      ++c.rows;
      c.within += r >= 0.75 && r <= 1.25;
      c.withinBefore += fileModel / ms >= 0.75 && fileModel / ms <= 1.25;
      c.lo = std::min(c.lo, r), c.hi = std::max(c.hi, r);
      const char* out = r < 0.75 || r > 1.25 ? " (out)" : "";
      if (markdown) {
        std::string frame = size, nodesByRanks = layout;
        frame.replace(frame.find('x'), 1, "×"), nodesByRanks.replace(nodesByRanks.find('x'), 1, "×");
        char spreadText[16] = "";
        if (spreadColumn) std::snprintf(spreadText, sizeof spreadText, "%.2f", spread);
        std::printf("| %s | %s | %s | %s | %.1f | %.1f | %.2f | %.1f | %.2f%s | %s |\n", link.c_str(),
                    nodesByRanks.c_str(), frame.c_str(), strategy.c_str(), ms, ppOut, ratio, now, r, out, spreadText);
      } else {
        std::printf("%-8s %-7s %-10s %-32s %9.2f %9.2f %6.2f %9.2f %6.2f%s\n", link.c_str(), layout.c_str(),
                    size.c_str(), strategy.c_str(), ms, fileModel, fileModel / ms, now, r, out);
      }
    }
  }
  int rows = 0, within = 0, before = 0;
  std::printf("%-16s %5s %14s %12s %16s\n", "link layout", "rows", "within before", "within now", "now / measured");
  for (const std::string& g : groups) {
    const Count& c = counts[g];
    std::printf("%-16s %5d %14d %12d %8.2f-%.2f\n", g.c_str(), c.rows, c.withinBefore, c.within, c.lo, c.hi);
    rows += c.rows, within += c.within, before += c.withinBefore;
  }
  std::printf("%-16s %5d %14d %12d\n", "all", rows, before, within);
}

}  // namespace bench
