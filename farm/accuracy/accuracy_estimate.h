// The accuracy estimate of a job (docs/accuracy.md, "Accuracy on request"):
// a pilot of a few views at reduced size and a few steps predicts the error
// of every classification x step x termination against the converged render,
// with the cost of each; a target chooses the cheapest setting that meets it.
//
// How (per pilot view, termination off unless said):
//   - both classifications at steps h1, 2h1, 4h1, 8h1 (h1 = 0.5 first);
//   - the convergence order p of each from the 4h stream,
//     p = log2(|I_2h - I_4h| / |I_h - I_2h|) (L1 over the image), checked
//     (usableRichardsonOrder: outside [0.6, 3.5] it falls back to 1, the
//     largest Richardson error, and the notes say so);
//   - the converged render estimated by Richardson from the pre-integrated
//     finest pair, I* = I_h + (I_h - I_2h) / (2^p - 1);
//   - a rendered step's error: expectedError (image_error.h) of its image plus
//     the termination's own difference (rendered at 2 h1 against the same
//     without termination) against I*: the 8-bit PSNR;
//   - a step between two rendered ones: the log of the error interpolated in
//     log h (images are not blended: two aliased renders averaged would look
//     better than either); below h1: I* + (I_h1 - I*) (h / h1)^p.
// A candidate below h1 is trusted only when h1 resolves the data (step_bound.h);
// a target whose cheapest trusted setting lies below 2 h1 halves h1 (down to
// 1/16, the converged step, whose pre-integrated render is then the reference
// itself): the Richardson limit of the finest pair is good against coarser
// steps' errors, not its own pair's.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "farm/accuracy/pilot_renderer.h"
#include "farm/accuracy/quality_setting.h"
#include "farm/accuracy/step_bound.h"

namespace farm {

// The pilot's size, the output's side over this: a job's pilot, shared by its
// outputs and calibrating their checks (and a target's, which chooses), and a
// still's own setting estimated alone (job_accuracy.cpp, estimateOptions).
constexpr int kPilotReduction = 8;
constexpr int kStillPilotReduction = 16;
// A still's own-setting pilot keeps at least this many pixels on the shorter
// side (a job's pilot and the checks 32): its stream renders about 9 times
// the output's samples per pixel, so at 32 a 320x180 still's pilot (64x36)
// marched 21 % of the output's samples; at 16 (29x16) under 5 %.
constexpr int kStillPilotMinSide = 16;
// The largest float opacity below 1. The converged render's rays run to the
// end; one stopped here leaves a transmittance of 2^-24 behind it, so no value
// of its image moves by more than 6e-8 (1.5e-5 of an 8-bit level), while the
// rays that saturate stop sampling (a still's stream, estimateOptions).
constexpr float kFloatOpaque = 1.0f - 0x1p-24f;

struct EstimateOptions {
  std::optional<float> target;      // dB; none: the table only
  QualitySpec quality;              // the knobs the job sets itself (*Given) stay fixed
  std::vector<int> views;           // the pilot's views (indices of the renderer's)
  int outputs = 1;                  // frames or views of the whole job (for its seconds)
  int parallelRenders = 1;          // render groups working at once
  int reduction = kPilotReduction;  // the pilot's size: the output's over this, per side ...
  int minSide = 32;                 // ... but at least this (and at most the output's)
  // The early termination of the renders the estimate takes without one (the
  // streams, the reference): 1 renders them as the converged render does;
  // kFloatOpaque stops their rays where nothing behind can change a float.
  float streamTermination = 1.0f;
  // False where no output beyond the pilot's views is checked (a still: its one
  // output is the pilot's view): a classification's stream at the pilot's steps
  // is then rendered only where the reference or a candidate's estimate needs
  // it (a job's own point step needs its own render, not the point order that
  // only the checks use), and the table's estimates stay the same.
  bool checksFollow = true;
};

struct CandidateEstimate {
  QualitySetting setting;
  double psnr = 0;              // dB, the worst pilot view
  double p999 = 0;              // levels, the worst pilot view
  double samplesPerOutput = 0;  // at the output's size, mean over the pilot views
  double seconds = 0;           // render seconds of the whole job on the given ranks (wall, as during the pilot)
  double cpuSeconds = 0;        // CPU seconds of one output: what settings are ranked by
  bool trusted = true;          // false: extrapolated below the pilot's steps where they do not resolve the data
  bool pareto = false;          // no other trusted candidate is both cheaper and more accurate
  std::vector<std::pair<int, double>> viewPsnr = {};  // per pilot view (the renderer's index): the estimate there
};

// Per classification: the order measured from the 4h stream.
struct OrderCheck {
  double measured = 0;  // worst (smallest) over the views; NaN when the images had converged
  double used = 2;
  bool fellBack = false;
  bool skipped = false;  // not rendered at the pilot's steps: no estimate needed it (EstimateOptions::checksFollow)
};

struct AccuracyTable {
  std::vector<CandidateEstimate> rows;
  int chosen = -1;  // the target's choice (the one candidate of a job without one); -1 when none reaches it
  int best = -1;    // the most accurate trusted candidate
  std::optional<float> target;
  OrderCheck order[2];  // [point, preintegrated]
  StepBound bound;      // the tightest over the pilot views
  std::vector<float> pilotSteps;
  int pilotViews = 0, pilotWidth = 0, pilotHeight = 0, pilotRenders = 0;
  double pilotSeconds = 0;     // wall time of the pilot
  double pilotCpuSeconds = 0;  // CPU time of its renders (the busiest rank's)
  // What early termination hid in the pilot over what it could have hidden:
  // sum |I_t - I_off| over sum of (1 - alpha) of the terminated pixels (checkFrame's bound).
  double terminationRatio = 1;
  std::vector<std::string> notes;  // fall-backs and refinements, in words

  const CandidateEstimate* choice() const { return chosen >= 0 ? &rows[size_t(chosen)] : nullptr; }
  const CandidateEstimate* find(const QualitySetting& s) const;
};

// Collective where the renderer is: every rank calls it alike. The table is
// complete on the root; other ranks have the same choice, order and pilot facts.
AccuracyTable estimateAccuracy(PilotRenderer& renderer, const EstimateOptions& options);

// The order p of a stream at h, 2h, 4h: log2(|I_2h - I_4h| / |I_h - I_2h|)
// (L1 over the values); NaN when the three agree to rounding (converged).
double richardsonOrder(const ChannelImage& h, const ChannelImage& h2, const ChannelImage& h4);
// The order the estimate uses: 2 for converged images (any order does); 1,
// the largest Richardson error, when the measured one lies outside [0.6, 3.5]
// (the fall-back); else the measured one, and when the coarser triple's
// (2h, 4h, 8h) is smaller, the order still rises towards the finer steps and
// the finest pair's lies beyond: 2 measured - coarser (at most 3.5).
double usableRichardsonOrder(double measured, double coarser = std::nan(""));
// Sum of |on - off| over the values of on's terminated pixels (opacity at
// least t); adds their sum of (1 - opacity) to `bound`: what termination hid
// and what it could have hidden.
double terminationHiddenSum(const PilotRender& on, const PilotRender& off, float t, double& bound);

// The pilot's size for an output of width x height.
std::pair<int, int> pilotSize(int width, int height, int reduction, int minSide);

// The check of one rendered frame or view: its error estimated from two small
// renders of the same view, as it renders. A setting whose step the data
// resolves is checked by its own Richardson pair (h, 2h); a coarser one
// against a pre-integrated pair at min(h, 1) and twice that. Early
// termination enters both streams alike and is bounded separately: per
// terminated pixel (1 - alpha) times `terminationRatio` (what the pilot
// measured of that bound; 1, the bound for colours up to 1, without one).
struct FrameCheck {
  double psnr = 0;                     // estimated, dB
  double p999 = 0;                     // levels
  double seconds = 0, cpuSeconds = 0;  // wall, and CPU time of its renders
  bool againstPreintegrated = false;   // the pair was pre-integrated (the step beyond the data bound)
};
struct CheckOptions {
  double order[2] = {2, 2};     // p per classification, from the pilot (OrderCheck::used)
  double terminationRatio = 1;  // AccuracyTable::terminationRatio
  int reduction = 8, minSide = 32;
};
FrameCheck checkFrame(PilotRenderer& renderer, int view, const QualitySetting& setting, const StepBound& bound,
                      const CheckOptions& options);

}  // namespace farm
