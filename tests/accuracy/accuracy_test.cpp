// The accuracy estimate in one process (farm/accuracy): the one definition of
// error, the estimate against the measured error of the same renders, the
// target's choice against a render of it, the refusal of an unreachable
// target, the job file's <quality target-psnr>.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "farm/accuracy/accuracy_estimate.h"
#include "farm/accuracy/accuracy_guard.h"
#include "farm/accuracy/estimate_report.h"
#include "farm/accuracy/image_error.h"
#include "farm/accuracy/local_pilot.h"
#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "farm/volume/generators.h"

using namespace farm;

namespace {

ChannelImage flat(int w, int h, float v) { return {w, h, 3, std::vector<float>(size_t(w) * size_t(h) * 3, v)}; }

TEST(ImageError, IsThePsnrOfTheEightBitValues) {
  const ChannelImage a = flat(10, 10, 0.5f);
  EXPECT_TRUE(std::isinf(imageError(a, a).psnr));
  EXPECT_EQ(imageError(a, a).p999, 0);
  ChannelImage b = a;
  b.values[0] = 0.5f + 1.0f / 255;  // one value one level off
  const ImageError e = imageError(b, a);
  EXPECT_NEAR(e.mse, 1.0 / 300, 1e-12);
  EXPECT_NEAR(e.psnr, 10 * std::log10(255.0 * 255.0 * 300), 1e-9);
  EXPECT_EQ(e.p999, 1);  // the 99.9th percentile of 100 pixels is the worst
  // A difference below half a level that rounds alike is no error: 8-bit values are what is compared.
  ChannelImage c = a;
  c.values[0] = 0.5f + 0.1f / 255;
  EXPECT_TRUE(std::isinf(imageError(c, a).psnr));
  EXPECT_THROW(imageError(flat(10, 9, 0), a), std::invalid_argument);
}

TEST(ImageError, ExpectedErrorOfRandomOffsetsMatchesTheRoundings) {
  // Values spread over the levels, shifted by 0.3 levels: 30 % of them round one level apart.
  ChannelImage a{100, 100, 3, {}}, b{100, 100, 3, {}};
  for (int i = 0; i < 30000; ++i) {
    a.values.push_back(float(i % 20000) / 20000.0f * 0.9f);
    b.values.push_back(a.values.back() + 0.3f / 255);
  }
  EXPECT_NEAR(expectedError(b, a).mse, 0.3, 1e-3);
  EXPECT_NEAR(imageError(b, a).mse, 0.3, 0.01);
}

TEST(AccuracyTag, RoundTrips) {
  OutputAccuracy a;
  a.psnr = 46.24;
  a.target = 45;
  a.setting = {Classification::PreIntegrated, 0.71f, 0.998f};
  a.finestStep = 0.5f;
  a.p999 = 3;
  a.outputs = 25;
  EXPECT_EQ(accuracyLine(a),
            "estimated psnr 46.2 dB (target 45; step 0.5-0.71, classification preintegrated, termination 0.998)");
  const std::optional<OutputAccuracy> b = parseAccuracyTag(accuracyTag(a));
  ASSERT_TRUE(b);
  EXPECT_NEAR(b->psnr, 46.2, 1e-9);
  EXPECT_EQ(*b->target, 45);
  EXPECT_EQ(b->setting, a.setting);
  EXPECT_EQ(b->finestStep, 0.5f);
  EXPECT_EQ(b->outputs, 25);
  EXPECT_FALSE(parseAccuracyTag("psnr=1;no"));
}

TEST(JobFile, TargetPsnrAndTheKnobsItSets) {
  const char* base =
      R"(<job kind="image"><dataset source="gen:marschner-lobb" resolution="16"/>%s<image width="8" height="8"/><keyframe/></job>)";
  auto parse = [&](const std::string& quality) {
    char xml[1024];
    std::snprintf(xml, sizeof xml, base, quality.c_str());
    return parseJobString(xml, "t.xml", ".");
  };
  const JobSpec plain = parse("");
  EXPECT_FALSE(plain.quality.targetPsnr);
  EXPECT_TRUE(plain.quality.estimate);
  const JobSpec t = parse(R"(<quality target-psnr="45" step="0.5"/>)");
  ASSERT_TRUE(t.quality.targetPsnr);
  EXPECT_EQ(*t.quality.targetPsnr, 45);
  EXPECT_TRUE(t.quality.stepGiven);
  EXPECT_FALSE(t.quality.classificationGiven);
  EXPECT_FALSE(t.quality.terminationGiven);
  // The user's step wins: every candidate has it.
  for (const QualitySetting& s : candidateSettings(t.quality)) EXPECT_EQ(s.step, 0.5f);
  EXPECT_EQ(candidateSettings(plain.quality).size(), 2 * stepLadder().size() * terminationLadder().size());
  EXPECT_THROW(parse(R"(<quality target-psnr="5"/>)"), std::exception);
  EXPECT_THROW(parse(R"(<quality target-psnr="45" estimate="false"/>)"), std::exception);
  EXPECT_FALSE(parse(R"(<quality estimate="false"/>)").quality.estimate);
}

// Marschner-Lobb 48^3 into 128^2: small, and not smooth at this size.
struct SmallScene {
  JobSpec job;
  BrickVolumePtr volume;
  LocalView view;
  ChannelImage converged;
  SmallScene() {
    job = parseJobString(R"(<job kind="image"><dataset source="gen:marschner-lobb" resolution="48"/>
      <transfer curves="6" sigma="0.025"/><image width="128" height="128"/>
      <keyframe azimuth="30" zenith="50" zoom="1.1"><range index="2" color="#3a7bd5" alpha="0.15"/>
      <range index="3" color="#f4a261" alpha="0.9"/></keyframe></job>)",
                         "small.xml", ".");
    volume = makeGenerator(job.dataset)->loadAll(0);
    view = {viewOf(job.keyframes.front()), job.keyframes.front().ranges, 128, 128};
    converged = renderLocal(job, *volume, view, convergedSetting()).image;
  }
  ImageError measured(const QualitySetting& s) const {
    return imageError(renderLocal(job, *volume, view, s).image, converged);
  }
};

const SmallScene& scene() {
  static const SmallScene s;
  return s;
}

// The small scene's job with a target, its pilot and the pilot's table.
struct Estimated {
  std::unique_ptr<JobSpec> job;  // where the pilot sees it
  std::unique_ptr<LocalPilot> pilot;
  AccuracyTable table;
};
Estimated estimateWithTarget(float target) {
  Estimated e;
  e.job = std::make_unique<JobSpec>(scene().job);
  e.job->quality.targetPsnr = target;
  e.pilot = std::make_unique<LocalPilot>(*e.job, *scene().volume, std::vector<LocalView>{scene().view});
  EstimateOptions o;
  o.target = target;
  o.quality = e.job->quality;
  o.views = {0};
  e.table = estimateAccuracy(*e.pilot, o);
  return e;
}

TEST(AccuracyEstimate, TargetIsMetByTheChoiceAndTheEstimateIsClose) {
  for (float target : {35.0f, 45.0f}) {
    const Estimated e = estimateWithTarget(target);
    const AccuracyTable& t = e.table;
    ASSERT_TRUE(t.choice()) << "target " << target << "\n" << estimateText(t);
    EXPECT_GE(t.choice()->psnr, target);
    PilotSummary summary = summaryOf(t, t.choice()->setting);
    summary.calibration = calibrateChecks(*e.pilot, summary, 0);
    AccuracyGuard guard(e.job->quality, summary);
    const OutputAccuracy out = guard.check(*e.pilot, 0);
    const ImageError m = scene().measured(guard.setting());
    EXPECT_GE(m.psnr, target - 1) << settingText(guard.setting());
    EXPECT_NEAR(out.psnr, m.psnr, 3.0) << settingText(guard.setting());
    // Every trusted candidate is on the front or beaten by one that is.
    int front = 0;
    for (const CandidateEstimate& r : t.rows) front += r.pareto;
    EXPECT_GT(front, 0);
  }
}

// A still's pilot (no check follows) renders only what its own setting's
// estimate needs: the same estimate as the pilot that renders both streams,
// from fewer renders and samples, with the point order said to be unmeasured.
TEST(AccuracyEstimate, AStillsPilotRendersOnlyWhatItsOwnEstimateNeeds) {
  JobSpec job = scene().job;
  job.quality.step = 0.5f;
  job.quality.stepGiven = job.quality.classificationGiven = job.quality.terminationGiven = true;
  job.quality.earlyTermination = 0.99f;
  LocalPilot pilot(job, *scene().volume, {scene().view});
  EstimateOptions o;
  o.quality = job.quality;
  o.views = {0};
  const AccuracyTable full = estimateAccuracy(pilot, o);
  o.checksFollow = false;
  const AccuracyTable lean = estimateAccuracy(pilot, o);
  ASSERT_TRUE(full.choice() && lean.choice());
  EXPECT_EQ(lean.choice()->setting, settingOf(job.quality));
  EXPECT_NEAR(lean.choice()->psnr, full.choice()->psnr, 1e-3);
  EXPECT_NEAR(lean.choice()->p999, full.choice()->p999, 1e-9);
  EXPECT_EQ(lean.pilotSteps, full.pilotSteps);
  EXPECT_LE(lean.pilotRenders + 6, full.pilotRenders) << lean.pilotRenders << " against " << full.pilotRenders;
  EXPECT_TRUE(lean.order[0].skipped);
  EXPECT_FALSE(full.order[0].skipped);
  EXPECT_FALSE(lean.order[1].skipped);
  EXPECT_NE(lean.notes.front().find("not measured"), std::string::npos) << lean.notes.front();
  EXPECT_DOUBLE_EQ(lean.choice()->samplesPerOutput, full.choice()->samplesPerOutput);
}

// A pilot that counts what the estimate asks of it: its bounds, its renders.
class CountingPilot : public PilotRenderer {
 public:
  explicit CountingPilot(PilotRenderer& inner) : inner_(inner) {}
  int views() const override { return inner_.views(); }
  std::pair<int, int> size(int view) const override { return inner_.size(view); }
  PilotRender render(int view, int width, int height, const QualitySetting& s) override {
    PilotRender r = inner_.render(view, width, height, s);
    rendered.push_back({s, r.samples});
    return r;
  }
  StepBound stepBound(int view) override {
    ++bounds;
    return inner_.stepBound(view);
  }
  int bounds = 0;
  std::vector<std::pair<QualitySetting, uint64_t>> rendered;  // every render's setting and samples

 private:
  PilotRenderer& inner_;
};

// A still's stream (the renders without early termination: the reference and
// its order) may stop its rays at kFloatOpaque, where what lies behind changes
// no value by more than 2^-24: the same estimate as the converged render's
// rays running on, at no more samples; the job's own terminated render as it is.
TEST(AccuracyEstimate, AStillsStreamStopsWhereNothingBehindChangesAFloat) {
  JobSpec job = scene().job;
  job.quality.step = 0.5f;
  job.quality.stepGiven = job.quality.classificationGiven = job.quality.terminationGiven = true;
  LocalPilot local(job, *scene().volume, {scene().view});
  EstimateOptions o;
  o.quality = job.quality;
  o.views = {0};
  o.checksFollow = false;
  CountingPilot running(local), stopping(local);
  const AccuracyTable ran = estimateAccuracy(running, o);
  o.streamTermination = kFloatOpaque;
  const AccuracyTable stopped = estimateAccuracy(stopping, o);
  ASSERT_TRUE(ran.choice() && stopped.choice());
  EXPECT_NEAR(stopped.choice()->psnr, ran.choice()->psnr, 1e-3);
  EXPECT_NEAR(stopped.choice()->p999, ran.choice()->p999, 1e-6);
  EXPECT_EQ(stopped.pilotSteps, ran.pilotSteps);
  ASSERT_EQ(stopped.pilotRenders, ran.pilotRenders);
  ASSERT_EQ(stopping.rendered.size(), running.rendered.size());
  uint64_t ranSamples = 0, stoppedSamples = 0;
  for (size_t i = 0; i < running.rendered.size(); ++i) {
    const QualitySetting& a = running.rendered[i].first;
    const QualitySetting& b = stopping.rendered[i].first;
    EXPECT_EQ(b.step, a.step);
    EXPECT_EQ(b.termination, a.termination < 1.0f ? a.termination : kFloatOpaque);
    ranSamples += running.rendered[i].second;
    stoppedSamples += stopping.rendered[i].second;
  }
  EXPECT_LT(stoppedSamples, ranSamples);
}

// A still's own setting at or above the pilot's finest step: no candidate's
// trust and no check hangs on the data's bound, so its estimate does not ask
// for one (a sweep of the time step's gradients) and says the same.
TEST(AccuracyEstimate, AStillsOwnSettingAsksNoStepBound) {
  JobSpec job = scene().job;
  job.quality.step = 0.5f;
  job.quality.stepGiven = job.quality.classificationGiven = job.quality.terminationGiven = true;
  LocalPilot local(job, *scene().volume, {scene().view});
  CountingPilot pilot(local);
  EstimateOptions o;
  o.quality = job.quality;
  o.views = {0};
  o.checksFollow = false;
  const AccuracyTable still = estimateAccuracy(pilot, o);
  EXPECT_EQ(pilot.bounds, 0);
  o.checksFollow = true;  // the same setting where checks follow: they need the bound
  const AccuracyTable checked = estimateAccuracy(pilot, o);
  EXPECT_EQ(pilot.bounds, 1);
  ASSERT_TRUE(still.choice() && checked.choice());
  EXPECT_NEAR(still.choice()->psnr, checked.choice()->psnr, 1e-3);
  // A step below the pilot's finest (1/16) is trusted only where the data's bound allows it: asked.
  job.quality.step = 1.0f / 32;
  o.quality = job.quality;
  o.checksFollow = false;
  estimateAccuracy(pilot, o);
  EXPECT_EQ(pilot.bounds, 2);
}

TEST(AccuracyEstimate, UnreachableTargetHasNoChoiceButABest) {
  const AccuracyTable t = estimateWithTarget(99).table;
  EXPECT_FALSE(t.choice());
  ASSERT_GE(t.best, 0);
  EXPECT_LT(t.rows[size_t(t.best)].psnr, 99);
  EXPECT_EQ(t.pilotSteps.front(), kConvergedStep);  // it looked as fine as it goes (the converged step) before it gave up
}

// The refine margin: a choice never lies within twice the pilot's finest step
// (there the Richardson limit of the finest pair is as far from the converged
// render as the choice itself), unless the pilot reached the converged step,
// whose render is the reference. A target that needs a fine step makes the
// pilot refine, and says so in the notes.
TEST(AccuracyEstimate, ChoiceStaysTwiceThePilotsFinestStepAbove) {
  for (float target : {35.0f, 45.0f, 50.0f}) {
    const AccuracyTable t = estimateWithTarget(target).table;
    ASSERT_TRUE(t.choice()) << "target " << target << "\n" << estimateText(t);
    const float finest = t.pilotSteps.front(), chosen = t.choice()->setting.step;
    if (finest > kConvergedStep) {
      EXPECT_GE(chosen, 2.0f * finest) << "target " << target << "\n" << estimateText(t);
    }
    bool refined = false;
    for (const std::string& n : t.notes) refined |= n.rfind("pilot refined to step", 0) == 0;
    EXPECT_EQ(refined, finest < 0.5f) << "target " << target;  // the pilot starts at 0.5
    if (target >= 45) {
      EXPECT_TRUE(refined) << "target " << target << "\n" << estimateText(t);
    }
  }
}

// A samples job checks every kSampleCheckStride-th view of a ring; a view in
// between takes the worse of the checked ones around it, the ring closing on
// view 0 (bench_sample_checks measures this against every view's error).
TEST(AccuracyGuard, ViewsBetweenCheckedOnesTakeTheWorseOfThem) {
  EXPECT_EQ(checkedAround(0, 18, 3), std::make_pair(0, 0));
  EXPECT_EQ(checkedAround(3, 18, 3), std::make_pair(3, 3));
  EXPECT_EQ(checkedAround(4, 18, 3), std::make_pair(3, 6));
  EXPECT_EQ(checkedAround(16, 18, 3), std::make_pair(15, 0));  // closed: after the last checked, view 0
  EXPECT_EQ(checkedAround(2, 3, 3), std::make_pair(0, 0));     // one checked view for a ring of three
  EXPECT_EQ(checkedAround(1, 1, 3), std::make_pair(0, 0));
  EXPECT_EQ(checkedAround(5, 9, 1), std::make_pair(5, 5));     // stride 1: every view its own
  JobSpec job = scene().job;
  job.quality.targetPsnr = 40;
  PilotSummary pilot;
  pilot.setting = {Classification::Point, 0.5f, 0.99f};
  AccuracyGuard guard(job.quality, pilot);
  OutputAccuracy a, b;
  a.psnr = 47.5, a.p999 = 2, a.outputs = 1, a.setting = pilot.setting;
  b.psnr = 44.0, b.p999 = 1, b.outputs = 1, b.setting = pilot.setting;
  const OutputAccuracy m = guard.between(a, b);
  EXPECT_EQ(m.psnr, 44.0);
  EXPECT_EQ(m.p999, 2);
  EXPECT_EQ(m.outputs, 1);
  EXPECT_EQ(m.setting, guard.setting());
  EXPECT_EQ(*m.target, 40);
  EXPECT_EQ(guard.total().outputs, 1);  // counted among the guard's outputs
  EXPECT_EQ(guard.total().psnr, 44.0);
}

TEST(AccuracyEstimate, OrderFallsBackOutsideItsRange) {
  EXPECT_EQ(usableRichardsonOrder(0.2), 1.0);
  EXPECT_EQ(usableRichardsonOrder(5.0), 1.0);
  EXPECT_EQ(usableRichardsonOrder(1.5), 1.5);
  EXPECT_EQ(usableRichardsonOrder(1.5, 1.0), 2.0);  // still rising: beyond the triple's
  EXPECT_EQ(usableRichardsonOrder(std::nan("")), 2.0);
}

TEST(StepBound, NarrowerTransferFunctionsAndSteeperDataBoundTheStep) {
  const BrickVolume& v = *scene().volume;
  const std::vector<float> g = brickGradients(v);
  JobSpec wide = scene().job, narrow = scene().job;
  wide.transfer.sigma = 0.1f;
  narrow.transfer.sigma = 0.01f;
  const TransferTable tw = makeTransferTable(wide, wide.keyframes.front().ranges);
  const TransferTable tn = makeTransferTable(narrow, narrow.keyframes.front().ranges);
  EXPECT_NEAR(transferWidth(tw), 0.1 * std::exp(0.5), 0.01);  // alpha / max slope of a Gaussian: sigma sqrt(e)
  const StepBound bw{transferWidth(tw), largestGradient(v, g, tw)}, bn{transferWidth(tn), largestGradient(v, g, tn)};
  EXPECT_GT(bw.gradient, 0);
  EXPECT_LT(bn.pointStep(), bw.pointStep());
  EXPECT_GE(bn.preintegratedStep(), 1.0);
}

}  // namespace
