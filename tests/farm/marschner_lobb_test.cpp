// The Marschner-Lobb render converges to the render of the analytic field as
// the step shrinks. The reference is an independent, plain ray march of
// MarschnerLobb::value itself (no voxels, no bricks, no skipping).
#include <gtest/gtest.h>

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
        // World box [lo, hi] is the field's [-1, 1]^3.
        const double u = 2.0 * (p.x - w.lo.x) / (w.hi.x - w.lo.x) - 1, v = 2.0 * (p.y - w.lo.y) / (w.hi.y - w.lo.y) - 1,
                     s = 2.0 * (p.z - w.lo.z) / (w.hi.z - w.lo.z) - 1;
        const StepSample smp = tf.lookup(float(MarschnerLobb::value(u, v, s)));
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

// The step error shrinks towards the reconstruction floor of the voxel grid,
// and a finer grid lowers that floor: the render converges to the analytic one.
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
      EXPECT_LT(e, previous);
      previous = e;
    }
    floorAt[which++] = previous;
  }
  EXPECT_LT(floorAt[1], floorAt[0] * 0.6) << "a finer grid must come closer to the analytic field";
}
