// The Marschner-Lobb render converges to the render of the analytic field as
// the step shrinks. The reference is an independent, plain ray march of
// MarschnerLobb::value itself (no voxels, no bricks, no skipping).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "farm/render/frame_setup.h"
#include "farm/volume/generators.h"
#include "test_scenes.h"

using namespace farm;

namespace {

// Front-to-back emission-absorption of the continuous field, fine steps.
PartialImage renderAnalytic(const VolumeInfo& info, const TransferTable& tf, const Camera& cam) {
  PartialImage img = PartialImage::full(cam.width(), cam.height());
  const Bounds3f w = info.worldBounds();
  const Vec3f lo = info.voxelZeroWorld(), hi = lo + toFloat(info.dims - Vec3i{1, 1, 1}) * info.spacing;
  const double dt = tf.step() * info.unitLength();
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      const Ray r = cam.ray(x, y);
      double t0 = 0, t1 = 1e30;
      for (int a = 0; a < 3; ++a) {
        double ta = (w.lo[a] - r.origin[a]) / r.direction[a], tb = (w.hi[a] - r.origin[a]) / r.direction[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      double T = 1, cr = 0, cg = 0, cb = 0;
      for (double t = t0; t <= t1; t += dt) {
        const Vec3f p = r.origin + r.direction * float(t);
        // The voxel centres span the field's [-1, 1]^3; the outer half voxel
        // of the volume's extent takes the value of the face (clamped).
        const auto field = [&](int a) {
          const double c = (p[a] - lo[a]) / (hi[a] - lo[a]);
          return std::clamp(2.0 * c - 1.0, -1.0, 1.0);
        };
        const StepSample smp = tf.lookup(float(MarschnerLobb::value(field(0), field(1), field(2))));
        cr += T * smp.r;
        cg += T * smp.g;
        cb += T * smp.b;
        T -= T * smp.alpha;
      }
      img.at(x, y) = {float(cr), float(cg), float(cb), float(1 - T)};
    }
  return img;
}

}  // namespace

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
    const PartialImage analytic = renderAnalytic(vol->info(), table(1.0 / 16), cam);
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
