// bench_accuracy's section "Accuracy on request": on scenes not made for the
// estimate, for targets of 35, 40, 45 and 50 dB, the job's own flow (the
// pilot's choice, then the check of the output, finer while it misses the
// target; farm/accuracy/) against a sweep of every uniform setting at the
// output's size: the estimate, the measured PSNR against the converged render
// (farm/accuracy/image_error.h, the one definition), the 99.9th percentile,
// the time, and the cheapest setting of the sweep that truly meets the target.
// The multi-rank row runs farm-render itself under mpirun.
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_measure.h"
#include "bench/bench_scenes.h"
#include "farm/accuracy/accuracy_guard.h"
#include "farm/accuracy/estimate_report.h"
#include "farm/accuracy/local_pilot.h"
#include "farm/image/image_io.h"
#include "farm/io/dataset_source.h"
#include "farm/io/vdb_file.h"
#include "farm/io/volume_import.h"
#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "farm/volume/generators.h"

namespace bench::request {

using farm::ImageError;
using farm::QualitySetting;

const char* const kT1 = "/usr/share/doc/insighttoolkit5-examples/examples/Data/KmeansTest_T1UCharRaw.nii.gz";
const char* const kBrainSmall = "/usr/share/doc/libvolpack1-dev/examples/brainsmall.den";

struct Scene {
  std::string id, description;
  farm::JobSpec job;  // an image job; every quality knob left to the estimate
  std::shared_ptr<const farm::VolumeSource> source;
  farm::BrickVolumePtr volume;
  farm::LocalView view;
  int ranks = 1;        // > 1: the job runs as farm-render under mpirun, one render group
  std::string jobFile;  // its job XML, without <quality> (the target is added per row)
};

struct SweepRow {
  QualitySetting setting;
  ImageError error;
  double seconds = 0;  // CPU seconds of one render (every thread)
};

struct TargetRow {
  float target = 0;
  bool refused = false;
  double bestPsnr = 0;     // when refused: the best the estimate found
  QualitySetting setting;  // what the output was rendered with (after its check)
  double pilotPsnr = 0;    // the pilot's estimate of the setting it chose
  double estimate = 0;     // what the output reports (its check)
  ImageError measured;
  double seconds = 0;                // CPU seconds of the output's render at its setting (the sweep's time of it)
  double estimateSeconds = 0;        // CPU seconds of the pilot and the check
  std::optional<SweepRow> cheapest;  // the sweep's cheapest setting that truly meets the target
  int rerenders = 0;
};

inline std::string f(const char* format, double v) {
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

// A job file of the examples with its dataset element replaced (the scans are imported into `dir`).
inline farm::JobSpec exampleWithDataset(const std::string& example, const std::string& dataset) {
  std::ifstream in(std::string(VOLFARM_SOURCE_DIR) + "/examples/" + example + ".xml");
  std::stringstream text;
  text << in.rdbuf();
  const std::string xml = std::regex_replace(text.str(), std::regex("<dataset[^>]*/>"), dataset);
  return farm::parseJobString(xml, example + ".xml", std::string(VOLFARM_SOURCE_DIR) + "/examples");
}

// Every knob the estimate's, as a job with only target-psnr in <quality> has them.
inline void freeQuality(farm::JobSpec& job) {
  job.quality.stepGiven = job.quality.classificationGiven = job.quality.terminationGiven = false;
}

inline void finishScene(Scene& s, int size) {
  freeQuality(s.job);
  s.job.image.width = s.job.image.height = size;
  s.source = farm::makeVolumeSource(s.job.dataset);
  s.volume = s.source->loadAll(0);
  const farm::Keyframe& k = s.job.keyframes.front();
  s.view = {farm::viewOf(k), k.ranges, size, size};
}

inline Scene generatorScene(const std::string& id, const std::string& example, int resolution, int size,
                            const std::function<void(farm::JobSpec&)>& change = {}) {
  Scene s;
  s.id = id;
  s.job = exampleJob(example);
  s.job.dataset.resolution = resolution;
  if (change) change(s.job);
  finishScene(s, size);
  const farm::Keyframe& k = s.job.keyframes.front();
  s.description = "`examples/" + example + ".xml` at " + std::to_string(resolution) + "^3, azimuth " +
                  f("%g", k.azimuth) + ", zenith " + f("%g", k.zenith) + ", zoom " + f("%g", k.zoom) + ", shading " +
                  farm::toString(s.job.effects.shading);
  return s;
}

// A Debian scan imported as farm-convert imports it (importVolume, writeVdb) into `dir`.
inline std::string importScan(const std::string& dir, const std::string& name, const std::string& input,
                              farm::VolumeFormat format, const farm::RawLayout& raw, float threshold,
                              const std::string& grid) {
  const std::string out = dir + "/" + name + ".vdb";
  if (!std::filesystem::exists(out)) farm::writeVdb(out, farm::importVolume(input, format, raw), threshold, grid);
  return out;
}

inline Scene scanScene(const std::string& id, const std::string& example, const std::string& vdb,
                       const std::string& grid, int size, const std::string& what,
                       const std::function<void(farm::JobSpec&)>& change = {}) {
  Scene s;
  s.id = id;
  s.job = exampleWithDataset(example, "<dataset source=\"vdb\" path=\"" + vdb + "\" grid=\"" + grid + "\"/>");
  if (change) change(s.job);
  finishScene(s, size);
  const farm::Keyframe& k = s.job.keyframes.front();
  s.description = what + ", the transfer function and shading of `examples/" + example + ".xml`, azimuth " +
                  f("%g", k.azimuth) + ", zenith " + f("%g", k.zenith) + ", zoom " + f("%g", k.zoom);
  return s;
}

// Times `render` (fastest of up to `repeats`, fewer once `budget` seconds are spent).
template <class Render>
double fastest(int repeats, double budget, Render&& render) {
  double best = std::numeric_limits<double>::infinity(), spent = 0;
  for (int i = 0; i < repeats && (i == 0 || spent < budget); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    render(i);
    const double t = secondsSince(t0);
    best = std::min(best, t);
    spent += t;
  }
  return best;
}

// Every setting at the output's size; its time the least CPU time of up to
// `repeats` renders (fewer once `budget` seconds are spent).
inline std::vector<SweepRow> sweep(const Scene& s, const farm::ChannelImage& converged, int repeats, double budget) {
  std::vector<SweepRow> rows;
  for (const QualitySetting& q : farm::candidateSettings(s.job.quality)) {
    farm::PilotRender r;
    double cpu = std::numeric_limits<double>::infinity();
    fastest(repeats, budget, [&](int i) {
      farm::PilotRender x = farm::renderLocal(s.job, *s.volume, s.view, q);
      cpu = std::min(cpu, x.cpuSeconds);
      if (i == 0) r = std::move(x);
    });
    rows.push_back({q, farm::imageError(r.image, converged), cpu});
  }
  return rows;
}

inline const SweepRow* sweepRowOf(const std::vector<SweepRow>& rows, const QualitySetting& q) {
  for (const SweepRow& r : rows)
    if (r.setting == q) return &r;
  return nullptr;
}

inline std::optional<SweepRow> cheapestMeeting(const std::vector<SweepRow>& rows, float target) {
  std::optional<SweepRow> best;
  for (const SweepRow& r : rows)
    if (r.error.psnr >= double(target) && (!best || r.seconds < best->seconds)) best = r;
  return best;
}

inline std::string settingShort(const QualitySetting& q) {
  return farm::classificationText(q.classification) + " " + farm::stepText(q.step) + ", term " +
         farm::terminationText(q.termination);
}

// The job's flow in one process: the pilot chooses, the guard checks the output.
inline TargetRow localRow(const Scene& s, float target, const std::vector<SweepRow>& rows) {
  TargetRow row;
  row.target = target;
  farm::JobSpec job = s.job;
  job.quality.targetPsnr = target;
  farm::LocalPilot pilot(job, *s.volume, {s.view});
  farm::EstimateOptions o;
  o.target = target;
  o.quality = job.quality;
  o.views = {0};
  const farm::AccuracyTable table = farm::estimateAccuracy(pilot, o);
  row.estimateSeconds = table.pilotCpuSeconds;
  if (std::getenv("VOLFARM_ACCURACY_DIAG") && target == 35.0f) {  // every candidate: the estimate against the sweep
    std::printf("%s", farm::estimateText(table).c_str());
    for (const farm::CandidateEstimate& e : table.rows)
      if (const SweepRow* r = sweepRowOf(rows, e.setting))
        std::printf("  diag %-28s est %6s measured %6s  d %+5.1f   est s %.3g  measured s %.3g\n",
                    settingShort(e.setting).c_str(), farm::psnrText(e.psnr).c_str(),
                    farm::psnrText(r->error.psnr).c_str(), e.psnr - r->error.psnr, e.seconds, r->seconds);
  }
  if (!table.choice()) {
    row.refused = true;
    row.bestPsnr = table.best >= 0 ? table.rows[size_t(table.best)].psnr : 0;
  } else {
    row.pilotPsnr = table.choice()->psnr;
    farm::PilotSummary summary = farm::summaryOf(table, table.choice()->setting);
    const double cpuBefore = farm::processCpuSeconds();
    summary.calibration = farm::calibrateChecks(pilot, summary, 0);
    row.estimateSeconds += farm::processCpuSeconds() - cpuBefore;
    farm::AccuracyGuard guard(job.quality, summary);
    // The output itself is the sweep's render of the same setting (the same pixels): not rendered twice.
    const farm::OutputAccuracy out = guard.check(pilot, 0);
    row.setting = guard.setting();
    row.estimate = out.psnr;
    row.rerenders = guard.finerSteps();
    row.estimateSeconds += guard.checkCpuSeconds();
    if (const SweepRow* r = sweepRowOf(rows, row.setting)) {
      row.measured = r->error;
      row.seconds = r->seconds;
    }
  }
  row.cheapest = cheapestMeeting(rows, target);
  return row;
}

inline farm::ChannelImage readRawChannels(const std::string& path, farm::Color background) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  int w = 0, h = 0;
  in >> magic >> w >> h;
  in.get();
  if (magic != "VFRGBA32F" || w <= 0 || h <= 0) throw std::runtime_error(path + ": not a VFRGBA32F raw image");
  farm::PartialImage img = farm::PartialImage::full(w, h);
  in.read(reinterpret_cast<char*>(img.pixels().data()), std::streamsize(sizeof(farm::RGBA) * img.pixels().size()));
  if (!in) throw std::runtime_error(path + ": truncated");
  return farm::colourChannels(img, background);
}

// The job through farm-render on `s.ranks` ranks (one render group), its
// output read back: the estimate and setting from its statistics line.
inline TargetRow mpiRow(const Scene& s, float target, const std::vector<SweepRow>& rows,
                        const farm::ChannelImage& converged, const std::string& dir) {
  TargetRow row;
  row.target = target;
  const std::string job = dir + "/" + s.id + "-" + f("%g", target) + ".xml", out = dir + "/" + s.id + ".raw",
                    log = dir + "/" + s.id + ".log";
  {
    std::ofstream x(job);
    x << std::regex_replace(s.jobFile, std::regex("<quality[^>]*/>"),
                            "<quality target-psnr=\"" + f("%g", target) + "\"/>");
  }
  std::filesystem::remove(out);
  const std::string cmd =
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe --quiet -np " +
      std::to_string(s.ranks) + " " + VOLFARM_BINARY_DIR + "/worker/farm-render " + job + " -o " + out +
      " --group-size " + std::to_string(s.ranks) + " > " + log + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream l(log);
  std::stringstream text;
  text << l.rdbuf();
  const std::string t = text.str();
  std::smatch m;
  row.cheapest = cheapestMeeting(rows, target);
  if (std::regex_search(t, m, std::regex("best estimated is ([0-9.]+|inf) dB"))) {
    row.refused = true;
    row.bestPsnr = m[1] == "inf" ? INFINITY : std::stod(m[1]);
    return row;
  }
  if (rc != 0) throw std::runtime_error("farm-render failed (" + log + "):\n" + t);
  if (!std::regex_search(t, m,
                         std::regex("estimated psnr ([0-9.]+|inf) dB \\(target [0-9.]+; step ([0-9.]+)(-[0-9.]+)?, "
                                    "classification (point|preintegrated), termination ([0-9.]+|off)\\)")))
    throw std::runtime_error("no statistics line in " + log);
  row.estimate = m[1] == "inf" ? INFINITY : std::stod(m[1]);
  row.setting = {m[4] == "preintegrated" ? farm::Classification::PreIntegrated : farm::Classification::Point,
                 std::stof(m[2]), m[5] == "off" ? 1.0f : std::stof(m[5])};
  if (std::regex_search(t, m, std::regex("accuracy: pilot ([0-9.]+) s, checks ([0-9.]+) s")))
    row.estimateSeconds = std::stod(m[1]) + std::stod(m[2]);
  row.measured = farm::imageError(readRawChannels(out, s.job.image.background), converged);
  if (const SweepRow* r = sweepRowOf(rows, row.setting)) row.seconds = r->seconds;
  return row;
}

// The estimate's cost on a video job as a user runs it: an example's job file
// through farm-render under mpirun, with its <quality> replaced by `quality`;
// the whole process's wall time and the statistics' accuracy lines.
struct VideoRun {
  std::string quality, accuracyLine, costLine;
  double seconds = 0;
};

inline VideoRun videoRun(const std::string& example, const std::string& quality, int ranks, const std::string& dir,
                         const std::string& name) {
  VideoRun run;
  run.quality = quality;
  std::ifstream in(std::string(VOLFARM_SOURCE_DIR) + "/examples/" + example + ".xml");
  std::stringstream text;
  text << in.rdbuf();
  const std::string job = dir + "/" + name + ".xml", out = dir + "/" + name + ".mkv", log = dir + "/" + name + ".log";
  {
    std::ofstream x(job);
    x << std::regex_replace(text.str(), std::regex("<quality[^>]*/>"), quality);
  }
  std::filesystem::remove(out);
  const std::string cmd = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe --quiet -np " +
                          std::to_string(ranks) + " " + VOLFARM_BINARY_DIR + "/worker/farm-render " + job + " -o " +
                          out + " > " + log + " 2>&1";
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system(cmd.c_str());
  run.seconds = secondsSince(t0);
  std::ifstream l(log);
  std::stringstream lines;
  lines << l.rdbuf();
  if (rc != 0) throw std::runtime_error("farm-render failed (" + log + "):\n" + lines.str());
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("estimated psnr", 0) == 0) run.accuracyLine = line;
    if (line.rfind("accuracy: pilot", 0) == 0) run.costLine = line;
  }
  std::filesystem::remove(out);
  return run;
}

// Rows that count: every one but a refusal of a target the sweep does not
// reach either (that refusal is right); a refusal of a reachable one fails every goal.
struct Goals {
  int rows = 0, met = 0, close = 0, cheap = 0, refusedRight = 0, refusedWrong = 0;
  int counted() const { return rows - refusedRight; }
};

inline void tally(Goals& g, const TargetRow& r) {
  ++g.rows;
  if (r.refused) {
    ++(r.cheapest ? g.refusedWrong : g.refusedRight);
    return;
  }
  if (r.measured.psnr >= double(r.target) - 1) ++g.met;
  if (std::fabs(r.estimate - r.measured.psnr) <= 2 || (std::isinf(r.estimate) && std::isinf(r.measured.psnr)))
    ++g.close;
  if (r.cheapest && r.seconds <= 1.3 * r.cheapest->seconds) ++g.cheap;
}

inline void table(std::ostringstream& md, const std::vector<TargetRow>& rows) {
  md << "| target dB | chosen (after the check) | estimate dB (pilot) | measured dB | p99.9 levels | CPU s/frame | "
        "estimate's CPU s | sweep's cheapest meeting it | its CPU s/frame | time ratio |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const TargetRow& r : rows) {
    const std::string cheapest =
        r.cheapest ? settingShort(r.cheapest->setting) + " (" + farm::psnrText(r.cheapest->error.psnr) + ")" : "none";
    const std::string cheapT = r.cheapest ? f("%.3g", r.cheapest->seconds) : "";
    if (r.refused) {
      md << "| " << f("%g", r.target) << " | refused: best estimated " << farm::psnrText(r.bestPsnr) << " dB | | | | | "
         << f("%.3g", r.estimateSeconds) << " | " << cheapest << " | " << cheapT << " | |\n";
      continue;
    }
    md << "| " << f("%g", r.target) << " | " << settingShort(r.setting)
       << (r.rerenders ? " (" + std::to_string(r.rerenders) + " finer)" : "") << " | " << farm::psnrText(r.estimate)
       << (r.pilotPsnr > 0 ? " (" + farm::psnrText(r.pilotPsnr) + ")" : "") << " | " << farm::psnrText(r.measured.psnr)
       << " | " << f("%g", r.measured.p999) << " | " << f("%.3g", r.seconds) << " | " << f("%.3g", r.estimateSeconds)
       << " | " << cheapest << " | " << cheapT << " | "
       << (r.cheapest && r.cheapest->seconds > 0 ? f("%.2f", r.seconds / r.cheapest->seconds) : "") << " |\n";
  }
  md << "\n";
}

}  // namespace bench::request
