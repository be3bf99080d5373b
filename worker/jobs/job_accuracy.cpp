#include "worker/jobs/job_accuracy.h"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "farm/accuracy/step_bound.h"
#include "farm/animation/time_sample.h"
#include "farm/render/frame_setup.h"
#include "worker/compositing/mpi_waiting.h"

namespace worker {

namespace {

std::string broadcast(std::string s, MPI_Comm comm) {
  int n = int(s.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, comm);
  s.resize(size_t(n));
  MPI_Bcast(s.data(), n, MPI_CHAR, 0, comm);
  return s;
}

std::vector<double> broadcast(std::vector<double> v, MPI_Comm comm) {
  int n = int(v.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, comm);
  v.resize(size_t(n));
  MPI_Bcast(v.data(), n, MPI_DOUBLE, 0, comm);
  return v;
}

farm::Color backgroundOf(const farm::JobSpec& job) {
  return job.kind == farm::JobKind::Video ? job.video.background : job.image.background;
}

std::string refusalOf(const farm::JobSpec& job, const farm::AccuracyTable& t) {
  std::string where = job.sourceFile.empty() ? "job" : job.sourceFile;
  where += ":" + std::to_string(job.quality.line);
  std::string m = where + ": quality target-psnr=\"" + fmt::format("{:g}", *job.quality.targetPsnr) +
                  "\" is not reachable for this job: ";
  if (t.best >= 0) {
    const farm::CandidateEstimate& b = t.rows[size_t(t.best)];
    m += "the best estimated is " + farm::psnrText(b.psnr) + " dB (" + farm::settingText(b.setting) + ")";
  } else {
    m += "no setting's estimate can be trusted";
  }
  const farm::QualitySpec& q = job.quality;
  if (q.stepGiven || q.classificationGiven || q.terminationGiven)
    m += "; lower the target, or leave the step, classification and early-termination to it";
  else
    m += "; lower the target";
  return m;
}

}  // namespace

GroupPilot::GroupPilot(FrameRenderer& renderer, const farm::JobSpec& job, std::function<FrameRequest(int)> request,
                       int views, bool maps)
    : renderer_(renderer), job_(job), request_(std::move(request)), views_(views), maps_(maps) {}

std::pair<int, int> GroupPilot::size(int view) const {
  const FrameRequest r = request_(view);
  return {r.width, r.height};
}

FrameRequest GroupPilot::request(int view, const farm::QualitySetting& setting) const {
  FrameRequest r = request_(view);
  r.quality = farm::withSetting(job_.quality, setting);
  return r;
}

void GroupPilot::prepare(int view) {
  // What the job's own frame of this view loads (its steps, light volume,
  // surfaces) is the job's work, not the estimate's: loaded before the
  // estimate's clocks start, once for the view's renders and its bound.
  if (view == prepared_) return;
  FrameRequest own = request_(view);
  own.layers = false;
  const double start = MPI_Wtime();
  renderer_.prepare(own);
  prepareSeconds_ += MPI_Wtime() - start;
  prepared_ = view;
}

farm::PilotRender GroupPilot::render(int view, int width, int height, const farm::QualitySetting& setting) {
  FrameRequest req = request(view, setting);
  req.width = width;
  req.height = height;
  req.layers = false;
  req.stats = &stats_;
  req.waitAsleep = req.wholeBrickReach = costOnly_;
  prepare(view);
  const uint64_t before = stats_.samples;
  const double start = MPI_Wtime(), cpuStart = farm::processCpuSeconds();
  farm::PilotRender out;
  if (maps_) {
    const std::vector<farm::PartialImage> maps = renderer_.renderMaps(req);
    if (root()) {
      out.image = farm::opacityChannels(maps);
      out.opacity = out.image;
    }
  } else {
    const farm::PartialImage img = renderer_.render(req);
    if (root()) {
      out.image = farm::colourChannels(img, backgroundOf(job_));
      out.opacity = {width, height, 1, std::vector<float>(size_t(width) * size_t(height))};
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) out.opacity.values[size_t(y) * size_t(width) + size_t(x)] = img.get(x, y).a;
    }
  }
  out.seconds = MPI_Wtime() - start;
  const double cpu = farm::processCpuSeconds() - cpuStart;
  cpu_ += cpu;
  // The busiest rank's CPU bounds the group; the samples are every rank's: one collective for both.
  int ranks = 1;
  MPI_Comm_size(renderer_.group(), &ranks);
  const double mine[2] = {cpu, double(stats_.samples - before)};
  std::vector<double> all(2 * size_t(ranks));
  std::vector<MPI_Request> gathered(1, MPI_REQUEST_NULL);
  MPI_Iallgather(mine, 2, MPI_DOUBLE, all.data(), 2, MPI_DOUBLE, renderer_.group(), &gathered[0]);
  waitAllRequests(costOnly_, gathered, MPI_STATUSES_IGNORE);
  for (int r = 0; r < ranks; ++r) {
    out.cpuSeconds = std::max(out.cpuSeconds, all[2 * size_t(r)]);
    out.samples += uint64_t(all[2 * size_t(r) + 1]);
  }
  // Per render and rank, for fits of the estimate's cost (fixed + per sample).
  spdlog::debug("estimate: render {}x{} {}: {} samples, {:.3f} CPU ms, {:.3f} ms (this rank)", width, height,
                farm::settingText(setting), stats_.samples - before, 1e3 * (farm::processCpuSeconds() - cpuStart),
                1e3 * out.seconds);
  return out;
}

farm::StepBound GroupPilot::stepBound(int view) {
  const FrameRequest req = request_(view);
  prepare(view);
  const farm::TimeSample ts = farm::sampleTime(req.time, renderer_.timesteps(), job_.effects.timeBlend);
  const int step = ts.weight >= 0.5f ? ts.step1 : ts.step0;
  // The same step and transfer function as the last view (a sample set's views of one time step, a
  // video's hold): the same bound, without its tables again.
  const auto sameRange = [](const farm::RangeSpec& a, const farm::RangeSpec& b) {
    return a.index == b.index && a.alpha == b.alpha;
  };
  if (step == gradientStep_ && boundKnown_ &&
      (maps_ || (req.ranges.size() == boundRanges_.size() &&
                 std::equal(req.ranges.begin(), req.ranges.end(), boundRanges_.begin(), sameRange))))
    return bound_;
  const double cpuStart = farm::processCpuSeconds();
  if (step != gradientStep_) {
    gradientVolume_ = renderer_.heldStep(step);
    gradients_ = farm::brickGradients(*gradientVolume_);
    gradientStep_ = step;
  }
  farm::StepBound b;
  if (maps_) {
    b.transferWidth = INFINITY;
    for (int c = 0; c < job_.transfer.curves; ++c) {
      const farm::TransferTable t = farm::makeCurveTable(job_, c);
      b.transferWidth = std::min(b.transferWidth, farm::transferWidth(t));
      b.gradient = std::max(b.gradient, farm::largestGradient(*gradientVolume_, gradients_, t));
    }
  } else {
    const farm::TransferTable t = farm::makeTransferTable(job_, req.ranges);
    b.transferWidth = farm::transferWidth(t);
    b.gradient = farm::largestGradient(*gradientVolume_, gradients_, t);
  }
  cpu_ += farm::processCpuSeconds() - cpuStart;
  MPI_Allreduce(MPI_IN_PLACE, &b.gradient, 1, MPI_DOUBLE, MPI_MAX, renderer_.group());
  bound_ = b;
  boundRanges_ = req.ranges;
  boundKnown_ = true;
  return b;
}

double GroupPilot::agree(double rootValue) {
  MPI_Bcast(&rootValue, 1, MPI_DOUBLE, 0, renderer_.group());
  return rootValue;
}

int pilotViewCount(const farm::JobSpec& job, int withTarget) { return job.quality.targetPsnr ? withTarget : 1; }

std::vector<int> spreadViews(int outputs, int count) {
  std::vector<int> v;
  count = std::max(1, std::min(count, outputs));
  for (int i = 0; i < count; ++i) {
    const int k = int((double(i) + 0.5) * double(outputs) / double(count));
    if (v.empty() || v.back() != k) v.push_back(std::min(k, outputs - 1));
  }
  return v;
}

std::vector<int> videoPilotFrames(const std::vector<FrameRequest>& frames, int timesteps, bool timeBlend, int count) {
  if (frames.empty()) return {};
  const farm::TimeSample first = farm::sampleTime(frames.front().time, timesteps, timeBlend);
  std::vector<int> same;
  for (size_t i = 0; i < frames.size(); ++i) {
    const farm::TimeSample t = farm::sampleTime(frames[i].time, timesteps, timeBlend);
    if (t.step0 == first.step0 && t.step1 == first.step1) same.push_back(int(i));
  }
  std::vector<int> views;
  for (int k : spreadViews(int(same.size()), count)) views.push_back(same[size_t(k)]);
  return views;
}

farm::EstimateOptions estimateOptions(const farm::JobSpec& job, const std::vector<int>& views, int outputs,
                                      int parallelRenders) {
  farm::EstimateOptions o;
  o.target = job.quality.targetPsnr;
  o.quality = job.quality;
  if (!o.target) o.quality.stepGiven = o.quality.classificationGiven = o.quality.terminationGiven = true;
  o.views = views;
  o.outputs = outputs;
  o.parallelRenders = parallelRenders;
  o.checksFollow = outputs > 1;  // a still's one output is the pilot's view: its estimate, unchecked
  // A still's own setting, estimated (no target to choose for): its pilot renders
  // about 9 times the output's samples per pixel (the pre-integrated stream at
  // four steps without early termination, beside the output's own terminated
  // step), so at an 8th of the side it cost 14 % of the output's samples; at a
  // 16th it costs under 4 % (docs/accuracy.md, "What the estimate costs"),
  // and a still of few pixels keeps 16 of them on the shorter side, not 32.
  // Its stream's rays stop where nothing behind them changes a float (the
  // estimates the same to 4 decimals on 8 stills; 0-19 % fewer of its samples).
  // A target's pilot renders the stream as before: its CPU seconds rank the settings.
  if (!o.checksFollow && !o.target) {
    o.reduction = farm::kStillPilotReduction;
    o.minSide = farm::kStillPilotMinSide;
    o.streamTermination = farm::kFloatOpaque;
  }
  return o;
}

JobQuality decideQuality(const farm::JobSpec& job, GroupPilot* pilot, MPI_Comm world, const std::vector<int>& views,
                         int outputs, int parallelRenders, const PilotKeeping& keeping) {
  JobQuality q;
  q.pilot.setting = farm::settingOf(job.quality);
  if (!job.quality.estimate) return q;
  // A target's pilot ranks the settings by its renders' CPU time, measured as
  // it always was (the group's waits spinning); every other render of the
  // estimate (a job's own setting, the checks' calibration, the checks) waits
  // asleep and skips by whole bricks (GroupPilot::costOnly), its CPU time
  // being only the estimate's cost.
  if (pilot) pilot->costOnly(true);
  int rank = 0;
  MPI_Comm_rank(world, &rank);
  const farm::EstimateOptions options = estimateOptions(job, views, outputs, parallelRenders);
  const bool keeps = keeping.memory && !keeping.key.empty();
  // A task of one output renders a leaner pilot (estimateOptions): not the outcome of one with more.
  const std::string key = keeping.key + (options.checksFollow ? "\noutputs checked" : "\none output");
  std::optional<KeptPilotOutcome> kept = keeps ? keeping.memory->find(key) : std::nullopt;
  int everyRankHasIt = kept ? 1 : 0;  // the ranks' memories agree, but every rank takes the same path
  MPI_Allreduce(MPI_IN_PLACE, &everyRankHasIt, 1, MPI_INT, MPI_MIN, world);
  if (everyRankHasIt) {
    q.pilot = kept->pilot;
    q.kept = true;
    return q;
  }
  std::vector<double> packed;
  std::string refusal;
  const double start = MPI_Wtime();
  if (pilot) {
    pilot->costOnly(!options.target);
    farm::AccuracyTable t = farm::estimateAccuracy(*pilot, options);
    pilot->costOnly(true);
    if (t.chosen >= 0) {  // the same on every rank of the pilot's group
      farm::PilotSummary summary = farm::summaryOf(t, t.rows[size_t(t.chosen)].setting);
      // The checks' calibration, where outputs are checked (a still's is the pilot's own estimate).
      if (options.checksFollow) summary.calibration = farm::calibrateChecks(*pilot, summary, views.front());
      packed = summary.pack();
    } else if (rank == 0) {
      refusal = refusalOf(job, t);
    }
    if (rank == 0) q.table = std::move(t);
  }
  // The job's own loading in the pilot's first renders is not the pilot's time.
  q.pilotSeconds = MPI_Wtime() - start - (pilot ? pilot->prepareSeconds() : 0.0);
  MPI_Bcast(&q.pilotSeconds, 1, MPI_DOUBLE, 0, world);
  refusal = broadcast(refusal, world);
  if (!refusal.empty()) throw TargetUnreachable(refusal);
  q.pilot = farm::PilotSummary::unpack(broadcast(packed, world));
  if (keeps) keeping.memory->keep(key, {q.pilot, q.pilotSeconds});
  return q;
}

AccuracyReport reportOf(const farm::AccuracyGuard& guard, const JobQuality& quality, const GroupPilot& checker,
                        double jobCpuSeconds, uint64_t jobSamples) {
  AccuracyReport r;
  r.estimateCpuSeconds = checker.cpuSeconds();
  r.jobCpuSeconds = jobCpuSeconds;
  r.estimateSamples = double(checker.stats().samples);
  r.jobSamples = double(jobSamples);
  r.total = guard.total();
  r.pilotSeconds = quality.pilotSeconds;
  r.pilotKept = quality.kept;
  r.checkSeconds = guard.checkSeconds();
  r.finerSteps = guard.finerSteps();
  r.calibration = guard.calibration();
  for (int k = 0; k < 2; ++k) {
    r.order[k].used = quality.pilot.order[k];
    r.order[k].fellBack = quality.pilot.fellBack[k];
    r.order[k].skipped = quality.pilot.orderSkipped[k];
  }
  return r;
}

AccuracyReport gatherAccuracy(const AccuracyReport& mine, bool groupRoot, MPI_Comm world) {
  const farm::OutputAccuracy& a = mine.total;
  constexpr int kFields = 17;
  const double row[kFields] = {groupRoot && a.outputs > 0 ? 1.0 : 0.0,
                               a.estimated() ? a.psnr : NAN,
                               a.p999,
                               a.setting.step,
                               a.finestStep,
                               a.setting.classification == farm::Classification::PreIntegrated ? 1.0 : 0.0,
                               a.setting.termination,
                               double(a.outputs),
                               mine.checkSeconds,
                               double(mine.finerSteps),
                               mine.calibration ? 1.0 : 0.0,
                               mine.calibration.value_or(0),
                               a.target ? double(*a.target) : NAN,
                               mine.estimateCpuSeconds,
                               mine.jobCpuSeconds,
                               mine.estimateSamples,
                               mine.jobSamples};
  int rank = 0, size = 1;
  MPI_Comm_rank(world, &rank);
  MPI_Comm_size(world, &size);
  std::vector<double> all(rank == 0 ? size_t(size) * kFields : 0);
  MPI_Request gathered = MPI_REQUEST_NULL;  // asleep: at a job's end, the ranks come as their last frames end
  MPI_Igather(row, kFields, MPI_DOUBLE, all.data(), kFields, MPI_DOUBLE, 0, world, &gathered);
  waitRequest(true, gathered);
  AccuracyReport out = mine;
  if (rank != 0) return out;
  out.total = {};
  out.checkSeconds = 0;
  out.finerSteps = 0;
  out.calibration.reset();
  out.estimateCpuSeconds = out.jobCpuSeconds = out.estimateSamples = out.jobSamples = 0;
  for (int r = 0; r < size; ++r) {
    const double* x = &all[size_t(r) * kFields];
    out.estimateCpuSeconds += x[13];  // every rank works, group root or not
    out.jobCpuSeconds += x[14];
    out.estimateSamples += x[15];
    out.jobSamples += x[16];
    if (x[0] == 0) continue;
    farm::OutputAccuracy o;
    o.psnr = x[1];
    o.p999 = x[2];
    o.setting = {x[5] != 0 ? farm::Classification::PreIntegrated : farm::Classification::Point, float(x[3]),
                 float(x[6])};
    o.finestStep = float(x[4]);
    o.outputs = int(x[7]);
    if (!std::isnan(x[12])) o.target = float(x[12]);
    out.total.merge(o);
    out.checkSeconds += x[8];
    out.finerSteps += int(x[9]);
    if (x[10] != 0 && !out.calibration) out.calibration = x[11];
  }
  if (out.total.outputs == 0) out.total = mine.total;
  return out;
}

std::string accuracyStatistics(const AccuracyReport& r, double renderSeconds) {
  std::string s = farm::accuracyLine(r.total) + "\n";
  s += std::string("accuracy: pilot ") +
       (r.pilotKept ? "kept from an earlier task of this job in this session"
                    : fmt::format("{:.2f}", r.pilotSeconds) + " s") +
       ", checks " +
       fmt::format("{:.2f}", r.checkSeconds) + " s";
  if (renderSeconds > 0)
    s += " (" + fmt::format("{:.1f}", 100.0 * (r.pilotSeconds + r.checkSeconds) / renderSeconds) +
         " % of the render time, " + fmt::format("{:.2f}", renderSeconds) + " s)";
  if (r.jobCpuSeconds > 0)
    s += "; its work " + fmt::format("{:.2f}", r.estimateCpuSeconds) + " CPU s of the job's " +
         fmt::format("{:.2f}", r.jobCpuSeconds) + " (" +
         fmt::format("{:.1f}", 100.0 * r.estimateCpuSeconds / r.jobCpuSeconds) + " %), " +
         fmt::format("{:.3g}", r.estimateSamples / 1e6) + " M samples beside the outputs' " +
         fmt::format("{:.4g}", r.jobSamples / 1e6) + " M (" +
         fmt::format("{:.1f}", r.jobSamples > 0 ? 100.0 * r.estimateSamples / r.jobSamples : 0.0) + " %)";
  const auto order = [&](int k) {
    return r.order[k].skipped ? std::string("not measured") : fmt::format("{:.2f}", r.order[k].used);
  };
  s += "; p99.9 " + fmt::format("{:g}", r.total.p999) + " levels; order p " + order(0) + " (point), " + order(1) +
       " (preintegrated)";
  for (int k = 0; k < 2; ++k)
    if (r.order[k].fellBack)
      s += std::string("; ") + (k ? "preintegrated" : "point") +
           ": the 4h stream's order was outside [0.6, 3.5], fell back to p = 1";
  if (r.calibration) s += "; checks calibrated by " + fmt::format("{:+.1f}", *r.calibration) + " dB on a pilot view";
  s += "; " + std::to_string(r.finerSteps) + " output" + (r.finerSteps == 1 ? "" : "s") + " went a step finer\n";
  return s;
}

}  // namespace worker
