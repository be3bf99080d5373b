// The Marschner-Lobb render converges to the render of the analytic field as
// the step shrinks. The reference is an independent, plain ray march of
// MarschnerLobb::value itself (no voxels, no bricks, no skipping).
#include <gtest/gtest.h>

#include <algorithm>

#include "farm/render/analytic_march.h"
#include "farm/render/frame_setup.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"

using namespace farm;

TEST(MarschnerLobb, AnalyticFormHasItsKnownRangeAndSymmetry) {
  double lo = 1e9, hi = -1e9;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j)
      for (int k = 0; k <= 40; ++k) {
        const double v = MarschnerLobb::value(-1 + i / 20.0, -1 + j / 20.0, -1 + k / 20.0);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_NEAR(MarschnerLobb::value(0.3, 0.4, 0.1), MarschnerLobb::value(-0.4, 0.3, 0.1), 1e-12);  // radial in x, y
}

// The step error shrinks to the reconstruction floor of the voxel grid, and a
// finer grid lowers that floor: the render converges to the analytic one.
TEST(MarschnerLobb, RenderConvergesToTheAnalyticFieldAsTheStepShrinks) {
  const int size = 40;
  const auto table = [](double step) {
    const auto tf = GaussianTransfer(6, 0.04f, std::vector<Color>(6, Color{1, 1, 1}), {0, 0.3f, 0, 0.3f, 0, 0.6f});
    return TransferTable([&](float x) { return tf(x); }, step);
  };
  double floorAt[2] = {0, 0};
  int which = 0;
  for (int n : {64, 160}) {
    auto vol = makeMarschnerLobb(n)->loadAll(0);
    const Camera cam = makeCamera({30, 60, 1}, vol->info(), size, size);
    const PartialImage analytic = marchAnalytic(vol->info(), table(1.0 / 16), cam, MarschnerLobb::value);
    RenderSettings s;
    s.earlyTermination = 1.0f;
    double previous = 1e9;
    for (double step : {2.0, 1.0, 0.5, 0.25}) {
      s.step = float(step);
      RenderStats st;
      const PartialImage img = render({vol.get()}, cam, table(step), s, st);
      const double e = farmtest::rmse(img, analytic);
      SCOPED_TRACE(testing::Message() << "resolution " << n << " step " << step << " rmse vs analytic " << e);
      // Midpoint segments converge fast: from step 1 on the error sits at the
      // floor (measured 0.0489, 0.0484, 0.0484 at 64^3), so it may only stay level.
      if (step >= 1.0)
        EXPECT_LT(e, previous);
      else
        EXPECT_LT(e, previous * 1.001);
      previous = std::min(previous, e);
    }
    floorAt[which++] = previous;
  }
  EXPECT_LT(floorAt[1], floorAt[0] * 0.6) << "a finer grid must come closer to the analytic field";
}
