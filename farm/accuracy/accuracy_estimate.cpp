#include "farm/accuracy/accuracy_estimate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <set>
#include <tuple>

namespace farm {

namespace {

constexpr double kMinOrder = 0.6, kMaxOrder = 3.5, kFallbackOrder = 1.0;
// The pilot refines down to the converged step itself: there its pre-integrated
// render is the reference by definition, not a Richardson limit, which at the
// finest pair is as far from the converged render as the pair's own error
// (measured at 512x512: 5-7 dB pessimistic at step 0.125 on the T1 head).
constexpr float kFinestPilotStep = kConvergedStep;
// A choice must lie this many times above the pilot's finest step: the
// Richardson limit of the finest pair is good against the error of coarser
// steps, not against its own pair's (measured: 4-8 dB pessimistic at the pair).
constexpr float kReferenceMargin = 2.0f;
// Below this mean difference per value the renders agree to float rounding: converged, any order does.
constexpr double kConvergedL1 = 1e-6;

int slot(Classification c) { return c == Classification::PreIntegrated ? 1 : 0; }

// --- channel image arithmetic (same shapes) ---------------------------------
ChannelImage blend(const ChannelImage& a, double wa, const ChannelImage& b, double wb) {
  ChannelImage o = a;
  for (size_t i = 0; i < o.values.size(); ++i) o.values[i] = float(wa * a.values[i] + wb * b.values[i]);
  return o;
}
ChannelImage plus(const ChannelImage& a, const ChannelImage& d, const ChannelImage& minus) {  // a + (d - minus)
  ChannelImage o = a;
  for (size_t i = 0; i < o.values.size(); ++i) o.values[i] += d.values[i] - minus.values[i];
  return o;
}
double meanAbsDifference(const ChannelImage& a, const ChannelImage& b) {
  double s = 0;
  for (size_t i = 0; i < a.values.size(); ++i) s += std::fabs(double(a.values[i]) - double(b.values[i]));
  return a.values.empty() ? 0 : s / double(a.values.size());
}
// I_h + (I_h - I_2h) / (2^p - 1): the Richardson limit of a pair.
ChannelImage richardson(const ChannelImage& h, const ChannelImage& h2, double p) {
  const double k = 1.0 / (std::pow(2.0, p) - 1.0);
  return blend(h, 1.0 + k, h2, -k);
}

}  // namespace

double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double richardsonOrder(const ChannelImage& h, const ChannelImage& h2, const ChannelImage& h4) {
  const double d1 = meanAbsDifference(h, h2), d2 = meanAbsDifference(h2, h4);
  if (d1 < kConvergedL1 && d2 < kConvergedL1) return std::nan("");
  if (d1 <= 0) return kMaxOrder + 1;
  return std::log2(d2 / d1);
}
double usableRichardsonOrder(double measured, double coarser) {
  if (std::isnan(measured)) return 2.0;
  if (!(measured >= kMinOrder && measured <= kMaxOrder)) return kFallbackOrder;
  // Still rising towards the finer steps (not yet asymptotic): the finest pair's
  // order lies beyond the triple's, by about the rise once more.
  if (!std::isnan(coarser) && coarser < measured) return std::min(kMaxOrder, 2 * measured - coarser);
  return measured;
}

namespace {

using RenderKey = std::tuple<int, float, float>;  // classification slot, step, termination
RenderKey keyOf(const QualitySetting& s) { return {slot(s.classification), s.step, s.termination}; }

struct ViewPilot {
  int view = 0;
  int width = 0, height = 0;  // the pilot's
  double pixelRatio = 1;      // output pixels over pilot pixels
  std::map<RenderKey, PilotRender> renders;
  const PilotRender& at(Classification c, float h, float t = 1.0f) const { return renders.at({slot(c), h, t}); }
};

// What the error estimate of one pilot view needs: its renders, the pilot's
// steps, each classification's Richardson limit and order, the reference
// (the pre-integrated limit) and where the termination was measured.
struct ViewModel {
  const ViewPilot& v;
  const std::vector<float>& steps;  // rendered, ascending
  const ChannelImage* limit;        // [point, preintegrated]
  const double* order;
  const ChannelImage& reference;
  Classification termClass;
  float termStep;

  bool rendered(Classification c, float h) const { return v.renders.count({slot(c), h, 1.0f}) > 0; }
  // The image with termination t's own difference added.
  ChannelImage withTermination(ChannelImage img, float t) const {
    if (t >= 1.0f) return img;
    return plus(img, v.at(termClass, termStep, t).image, v.at(termClass, termStep).image);
  }
  ImageError at(Classification c, float h, float t) const {
    if (rendered(c, h)) return expectedError(withTermination(v.at(c, h).image, t), reference);
    const auto own = v.renders.find({slot(c), h, t});  // its own terminated render, without an off one beside it
    if (t < 1.0f && own != v.renders.end()) return expectedError(own->second.image, reference);
    const float lo = steps.front(), hi = steps.back();
    if (h < lo) {  // I* + E(lo) (h / lo)^p: along the order from the finest render
      const double w = std::pow(double(h) / lo, order[slot(c)]);
      return expectedError(withTermination(blend(limit[slot(c)], 1 - w, v.at(c, lo).image, w), t), reference);
    }
    // Between two renders (or beyond the coarsest): the error's log against log h, linear. Images
    // are not blended: two aliased renders averaged would look better than either.
    float a = steps[steps.size() - 2], b = hi;
    for (size_t k = 0; k + 1 < steps.size(); ++k)
      if (steps[k] <= h && h <= steps[k + 1]) {
        a = steps[k];
        b = steps[k + 1];
        break;
      }
    const ImageError ea = at(c, a, t), eb = at(c, b, t);
    const double w = std::log(double(h) / a) / std::log(double(b) / a);
    const double la = std::log(std::max(ea.mse, 1e-12)), lb = std::log(std::max(eb.mse, 1e-12));
    ImageError e;
    e.mse = std::exp(la + w * (h > b ? std::max(lb - la, 0.0) : lb - la));  // beyond: never better than the coarsest
    e.psnr = psnrOfMse(e.mse);
    e.p999 = std::max(0.0, ea.p999 + w * (eb.p999 - ea.p999));
    return e;
  }
};

double samplesAt(const ViewPilot& v, const std::vector<float>& steps, Classification c, float h) {
  const auto it = v.renders.find({slot(c), h, 1.0f});
  if (it != v.renders.end()) return double(it->second.samples);
  float nearest = steps.front();
  for (float s : steps)
    if (std::fabs(std::log(s / h)) < std::fabs(std::log(nearest / h))) nearest = s;
  return double(v.at(c, nearest).samples) * double(nearest) / double(h);  // samples go as 1 / h
}

// seconds = a + b samples, least squares over the renders (a >= 0, b > 0).
struct CostFit {
  double a = 0, b = 0;
  double operator()(double samples) const { return a + b * samples; }
};
CostFit fitCost(const std::vector<std::pair<double, double>>& samplesSeconds) {
  CostFit f;
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [x, y] : samplesSeconds) {
    n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  if (n == 0 || sx <= 0) return f;
  const double den = n * sxx - sx * sx;
  if (n >= 2 && den > 0) {
    f.b = (n * sxy - sx * sy) / den;
    f.a = (sy - f.b * sx) / n;
  }
  if (!(f.b > 0) || f.a < 0) {  // noise: through the origin
    f.a = 0;
    f.b = sy / sx;
  }
  return f;
}

}  // namespace

double terminationHiddenSum(const PilotRender& on, const PilotRender& off, float t, double& bound) {
  if (on.opacity.empty()) return 0;
  const size_t ch = size_t(on.image.channels), och = size_t(on.opacity.channels);
  double hidden = 0;
  for (size_t px = 0; px < on.image.pixels(); ++px)
    for (size_t c = 0; c < ch; ++c) {
      const float op = on.opacity.values[px * och + (och == ch ? c : 0)];
      if (op < t - 1e-6f) continue;
      hidden += std::fabs(double(on.image.values[px * ch + c]) - double(off.image.values[px * ch + c]));
      bound += 1.0 - double(op);
    }
  return hidden;
}

const CandidateEstimate* AccuracyTable::find(const QualitySetting& s) const {
  for (const CandidateEstimate& r : rows)
    if (r.setting == s) return &r;
  return nullptr;
}

std::pair<int, int> pilotSize(int width, int height, int reduction, int minSide) {
  const int shorter = std::min(width, height);
  int k = std::max(1, reduction);
  while (k > 1 && shorter / k < minSide) --k;
  return {std::max(1, width / k), std::max(1, height / k)};
}

AccuracyTable estimateAccuracy(PilotRenderer& renderer, const EstimateOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  AccuracyTable table;
  table.target = o.target;
  const QualitySpec& q = o.quality;
  const std::vector<QualitySetting> candidates = candidateSettings(q);
  std::set<Classification> classes;
  for (const QualitySetting& s : candidates) classes.insert(s.classification);
  std::set<float> terms;
  for (const QualitySetting& s : candidates)
    if (s.termination < 1.0f) terms.insert(s.termination);
  const Classification termClass = classes.count(Classification::Point) ? Classification::Point : *classes.begin();

  std::vector<float> steps = {0.5f, 1.0f, 2.0f, 4.0f};
  std::set<float> extra;  // a step the job sets, rendered as it is
  if (q.stepGiven) extra.insert(q.step);
  std::vector<std::string> refinements;  // one note per refinement of the pilot
  const auto refineOnce = [&] {
    steps.insert(steps.begin(), steps.front() / 2);
    refinements.push_back("pilot refined to step " + stepText(steps.front()) + ": the target needs steps below " +
                          stepText(kReferenceMargin * steps[1]));
  };
  // One candidate (a job's own setting): the refinements its step needs, known
  // before any render (the loop below would find the same, one round each).
  if (!o.target && candidates.size() == 1)
    while (steps.front() > kFinestPilotStep && candidates.front().step < kReferenceMargin * steps.front()) refineOnce();
  // A classification's stream at the pilot's steps: for the reference
  // (pre-integrated), for the checks' order, or for a candidate between or
  // below the rendered steps; a candidate at a step the job sets is rendered as it is.
  const auto streamNeeded = [&](Classification c) {
    if (o.checksFollow || c == Classification::PreIntegrated) return true;
    for (const QualitySetting& s : candidates)
      if (s.classification == c && !extra.count(s.step)) return true;
    return false;
  };
  // The steps a stream renders: all, or where no check follows and its
  // candidates are rendered as they are, those the orders need (h1 to 8 h1).
  const auto streamSteps = [&](Classification c) {
    bool all = o.checksFollow;
    for (const QualitySetting& s : candidates)
      if (s.classification == c && !extra.count(s.step)) all = true;
    return all ? steps : std::vector<float>(steps.begin(), steps.begin() + std::min<size_t>(4, steps.size()));
  };
  // An off render at (c, h) beside the streams: a candidate's own image, or the
  // base of the termination's difference; not for a candidate whose own
  // terminated render at the pilot's second step is its image (a still's own setting).
  const auto offNeeded = [&](Classification c, float h) {
    if (o.checksFollow) return true;  // the checks' termination ratio
    for (const QualitySetting& s : candidates) {
      const bool ownTerminated = s.termination < 1.0f && s.classification == termClass && s.step == steps[1];
      if (ownTerminated) continue;
      if (s.termination < 1.0f && c == termClass && h == steps[1]) return true;
      if (s.classification == c && s.step == h) return true;
    }
    return false;
  };

  std::vector<ViewPilot> pilots;
  for (int v : o.views) {
    ViewPilot p;
    p.view = v;
    const auto [w, h] = renderer.size(v);
    std::tie(p.width, p.height) = pilotSize(w, h, o.reduction, o.minSide);
    p.pixelRatio = double(w) * double(h) / (double(p.width) * double(p.height));
    pilots.push_back(std::move(p));
  }
  table.pilotViews = int(pilots.size());
  if (!pilots.empty()) table.pilotWidth = pilots.front().width, table.pilotHeight = pilots.front().height;

  // Bounds: per view, the tightest kept. Only a candidate below the pilot's
  // finest step asks for one (trusted), and the checks that follow (and a
  // target's refinements) may: a still's own setting at or above it does not,
  // and skips the data's gradients (a sweep of the whole time step).
  bool boundNeeded = o.checksFollow || o.target.has_value();
  for (const QualitySetting& s : candidates) boundNeeded = boundNeeded || s.step < steps.front();
  std::vector<StepBound> bounds;
  if (boundNeeded)
    for (const ViewPilot& p : pilots) bounds.push_back(renderer.stepBound(p.view));
  table.bound = bounds.empty() ? StepBound{} : bounds.front();
  for (const StepBound& b : bounds)
    if (b.pointStep() < table.bound.pointStep()) table.bound = b;

  auto ensure = [&](ViewPilot& p, const QualitySetting& s) {
    if (p.renders.count(keyOf(s))) return;
    QualitySetting rendered = s;  // kept under its own key: the stream's, without termination
    if (s.termination >= 1.0f) rendered.termination = o.streamTermination;
    p.renders[keyOf(s)] = renderer.render(p.view, p.width, p.height, rendered);
    table.pilotCpuSeconds += p.renders[keyOf(s)].cpuSeconds;
    ++table.pilotRenders;
  };

  for (int round = 0;; ++round) {
    for (ViewPilot& p : pilots) {
      std::set<Classification> rendered = classes;
      rendered.insert(Classification::PreIntegrated);  // the reference
      for (Classification c : rendered) {
        if (streamNeeded(c))
          for (float h : streamSteps(c)) ensure(p, {c, h, 1.0f});
        if (classes.count(c))
          for (float h : extra)
            if (offNeeded(c, h)) ensure(p, {c, h, 1.0f});
      }
      for (float t : terms) {  // beside the off render at that step
        if (offNeeded(termClass, steps[1])) ensure(p, {termClass, steps[1], 1.0f});
        ensure(p, {termClass, steps[1], t});
      }
    }
    table.pilotSteps = steps;

    // The table, from the images (the root's).
    table.rows.clear();
    if (renderer.root()) {
      std::vector<std::vector<ImageError>> errors(candidates.size());
      std::vector<double> samples(candidates.size(), 0.0);
      for (int k = 0; k < 2; ++k)
        table.order[k] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), false};
      std::vector<std::pair<double, double>> costData[2];
      for (const ViewPilot& p : pilots) {
        double order[2] = {2, 2};
        ChannelImage limit[2];
        for (Classification c : {Classification::Point, Classification::PreIntegrated}) {
          if (!p.renders.count({slot(c), steps[0], 1.0f})) continue;
          const double m = richardsonOrder(p.at(c, steps[0]).image, p.at(c, steps[1]).image, p.at(c, steps[2]).image);
          const double coarser = steps.size() > 3 ? richardsonOrder(p.at(c, steps[1]).image, p.at(c, steps[2]).image,
                                                                    p.at(c, steps[3]).image)
                                                  : std::nan("");
          order[slot(c)] = usableRichardsonOrder(m, coarser);
          OrderCheck& oc = table.order[slot(c)];
          if (!std::isnan(m) && (std::isinf(oc.measured) || m < oc.measured)) oc.measured = m;
          if (!std::isnan(m) && (m < kMinOrder || m > kMaxOrder)) oc.fellBack = true;
          oc.used = std::min(oc.used, order[slot(c)]);
          limit[slot(c)] = richardson(p.at(c, steps[0]).image, p.at(c, steps[1]).image, order[slot(c)]);
          for (const auto& [key, r] : p.renders)
            if (std::get<0>(key) == slot(c) && std::get<2>(key) == 1.0f)
              costData[slot(c)].push_back({double(r.samples), r.cpuSeconds});
        }
        const ChannelImage& reference =
            steps[0] <= kConvergedStep ? p.at(Classification::PreIntegrated, steps[0]).image : limit[1];
        const ViewModel model{p, steps, limit, order, reference, termClass, steps[1]};
        for (size_t i = 0; i < candidates.size(); ++i) {
          const QualitySetting& s = candidates[i];
          errors[i].push_back(model.at(s.classification, s.step, s.termination));
          double fraction = 1;
          const auto own = p.renders.find(keyOf(s));
          if (s.termination < 1.0f && !p.renders.count({slot(s.classification), s.step, 1.0f}) &&
              own != p.renders.end()) {  // its own terminated render alone
            samples[i] += double(own->second.samples) * p.pixelRatio / double(pilots.size());
            continue;
          }
          if (s.termination < 1.0f) {
            const PilotRender& on = p.at(termClass, steps[1], s.termination);
            const PilotRender& off = p.at(termClass, steps[1]);
            fraction = off.samples ? double(on.samples) / double(off.samples) : 1.0;
          }
          samples[i] += samplesAt(p, steps, s.classification, s.step) * fraction * p.pixelRatio / double(pilots.size());
        }
      }
      for (int k = 0; k < 2; ++k) {
        if (std::isinf(table.order[k].measured)) table.order[k].measured = std::nan("");
        if (std::isinf(table.order[k].used)) table.order[k].used = 2;  // not rendered, or converged: any order does
      }
      double hidden = 0, bound = 0;
      for (const ViewPilot& p : pilots)
        for (float t : terms) {
          if (!p.renders.count({slot(termClass), steps[1], 1.0f})) continue;  // no check follows to use the ratio
          const PilotRender& on = p.at(termClass, steps[1], t);
          const PilotRender& off = p.at(termClass, steps[1]);
          hidden += terminationHiddenSum(on, off, t, bound);
        }
      table.terminationRatio = bound > 0 ? std::clamp(hidden / bound, 0.0, 1.0) : 1.0;
      const CostFit fit[2] = {fitCost(costData[0]), fitCost(costData[1])};
      // Settings are ranked by CPU time (the work); the whole job's seconds are
      // wall seconds as this machine gave them during the pilot.
      double wall = 0, cpu = 0;
      for (const ViewPilot& p : pilots)
        for (const auto& [key, r] : p.renders) wall += r.seconds, cpu += r.cpuSeconds;
      const double wallPerCpu = cpu > 0 ? wall / cpu : 1.0;
      for (size_t i = 0; i < candidates.size(); ++i) {
        CandidateEstimate e;
        e.setting = candidates[i];
        e.psnr = std::numeric_limits<double>::infinity();
        for (size_t k = 0; k < errors[i].size(); ++k) {
          const ImageError& err = errors[i][k];
          e.psnr = std::min(e.psnr, err.psnr);
          e.p999 = std::max(e.p999, err.p999);
          e.viewPsnr.push_back({pilots[k].view, err.psnr});
        }
        e.samplesPerOutput = samples[i];
        e.cpuSeconds = fit[slot(e.setting.classification)](samples[i]);
        e.seconds = double(o.outputs) * e.cpuSeconds * wallPerCpu / double(std::max(1, o.parallelRenders));
        e.trusted =
            e.setting.step >= steps.front() || steps.front() <= table.bound.forClassification(e.setting.classification);
        table.rows.push_back(e);
      }
      for (CandidateEstimate& a : table.rows) {
        if (!a.trusted) continue;
        a.pareto = true;
        for (const CandidateEstimate& b : table.rows)
          if (b.trusted && b.cpuSeconds <= a.cpuSeconds && b.psnr >= a.psnr &&
              (b.cpuSeconds < a.cpuSeconds || b.psnr > a.psnr)) {
            a.pareto = false;
            break;
          }
      }
      for (size_t i = 0; i < table.rows.size(); ++i) {
        const CandidateEstimate& r = table.rows[i];
        if (!r.trusted) continue;
        if (table.best < 0 || r.psnr > table.rows[size_t(table.best)].psnr) table.best = int(i);
        if (o.target && r.psnr >= double(*o.target) &&
            (table.chosen < 0 || r.cpuSeconds < table.rows[size_t(table.chosen)].cpuSeconds))
          table.chosen = int(i);
      }
      if (!o.target && table.rows.size() == 1) table.chosen = 0;  // a job's own setting, estimated
    }
    // Refine where the target needs steps below the pilot's: the root decides for every rank.
    bool refine = false;
    if (renderer.root() && (o.target || candidates.size() == 1) && steps.front() > kFinestPilotStep) {
      const CandidateEstimate* c = table.choice();
      refine = !c || c->setting.step < kReferenceMargin * steps.front();
    }
    if (renderer.agree(refine ? 1.0 : 0.0) == 0.0) break;
    table.chosen = table.best = -1;
    refineOnce();
  }
  for (Classification c : classes) table.order[slot(c)].skipped = !streamNeeded(c);  // alike on every rank
  table.notes.clear();
  for (int k = 0; k < 2; ++k) {
    const OrderCheck& oc = table.order[k];
    const char* name = k ? "preintegrated" : "point";
    char b[200];
    if (oc.skipped)
      std::snprintf(b, sizeof b, "%s: order not measured (only the job's own step was rendered: no check follows)",
                    name);
    else if (oc.fellBack)
      std::snprintf(b, sizeof b,
                    "%s: order p measured %.2f from the 4h stream, outside [%.1f, %.1f]: fell back to p = %.0f", name,
                    oc.measured, kMinOrder, kMaxOrder, kFallbackOrder);
    else if (std::isnan(oc.measured))
      std::snprintf(b, sizeof b, "%s: the pilot's steps agree to rounding (converged)", name);
    else
      std::snprintf(b, sizeof b, "%s: order p %.2f from the 4h stream", name, oc.measured);
    table.notes.push_back(b);
  }
  table.notes.insert(table.notes.end(), refinements.begin(), refinements.end());
  // The choice and order on every rank (only the root has the images).
  const int chosen = int(renderer.agree(double(table.chosen)));
  for (int k = 0; k < 2; ++k) {
    table.order[k].used = renderer.agree(table.order[k].used);
    table.order[k].fellBack = renderer.agree(table.order[k].fellBack ? 1.0 : 0.0) != 0.0;
  }
  if (!renderer.root()) {
    table.rows.clear();
    for (const QualitySetting& s : candidates) {
      CandidateEstimate e;
      e.setting = s;
      table.rows.push_back(e);
    }
  }
  table.chosen = chosen;
  table.terminationRatio = renderer.agree(table.terminationRatio);
  table.best = int(renderer.agree(double(table.best)));
  table.pilotSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return table;
}

FrameCheck checkFrame(PilotRenderer& renderer, int view, const QualitySetting& s, const StepBound& bound,
                      const CheckOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const auto [w, h] = renderer.size(view);
  const auto [pw, ph] = pilotSize(w, h, o.reduction, o.minSide);
  FrameCheck check;
  const PilotRender a = renderer.render(view, pw, ph, s);
  check.cpuSeconds += a.cpuSeconds;
  ChannelImage limit;
  if (s.step <= bound.forClassification(s.classification)) {
    const PilotRender b = renderer.render(view, pw, ph, {s.classification, s.step * 2, s.termination});
    check.cpuSeconds += b.cpuSeconds;
    if (renderer.root()) limit = richardson(a.image, b.image, o.order[slot(s.classification)]);
  } else {
    check.againstPreintegrated = true;
    const float hr = std::min(s.step, 1.0f);
    const PilotRender r1 = renderer.render(view, pw, ph, {Classification::PreIntegrated, hr, s.termination});
    const PilotRender r2 = renderer.render(view, pw, ph, {Classification::PreIntegrated, hr * 2, s.termination});
    check.cpuSeconds += r1.cpuSeconds + r2.cpuSeconds;
    if (renderer.root()) limit = richardson(r1.image, r2.image, o.order[1]);
  }
  if (renderer.root()) {
    // The termination's share: what the terminated rays can have hidden, as the pilot measured it.
    if (s.termination < 1.0f && !a.opacity.empty()) {
      const size_t ch = size_t(a.image.channels), och = size_t(a.opacity.channels);
      for (size_t px = 0; px < a.image.pixels(); ++px)
        for (size_t c = 0; c < ch; ++c) {
          const float op = a.opacity.values[px * och + (och == ch ? c : 0)];
          if (op < s.termination - 1e-6f) continue;
          const float hidden = float(o.terminationRatio) * (1.0f - op);
          float& l = limit.values[px * ch + c];
          l += l >= a.image.values[px * ch + c] ? hidden : -hidden;  // away from the image: the error grows
        }
    }
    const ImageError e = expectedError(a.image, limit);
    check.psnr = e.psnr;
    check.p999 = e.p999;
  }
  check.psnr = renderer.agree(check.psnr);
  check.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return check;
}

}  // namespace farm
