#include "farm/render/analytic_march.h"

#include <tbb/parallel_for.h>

#include <algorithm>

namespace farm {

PartialImage marchAnalytic(const VolumeInfo& info, const TransferTable& tf, const Camera& cam,
                           const std::function<double(double, double, double)>& field) {
  PartialImage img = PartialImage::full(cam.width(), cam.height());
  const Bounds3f w = info.worldBounds();
  const Vec3f lo = info.voxelZeroWorld(), hi = lo + toFloat(info.dims - Vec3i{1, 1, 1}) * info.spacing;
  const double dt = tf.step() * info.unitLength();
  tbb::parallel_for(0, cam.height(), [&](int y) {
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
        const auto cube = [&](int a) {
          const double c = (p[a] - lo[a]) / (hi[a] - lo[a]);
          return std::clamp(2.0 * c - 1.0, -1.0, 1.0);
        };
        const StepSample smp = tf.lookup(float(field(cube(0), cube(1), cube(2))));
        cr += T * smp.r;
        cg += T * smp.g;
        cb += T * smp.b;
        T -= T * smp.alpha;
      }
      img.at(x, y) = {float(cr), float(cg), float(cb), float(1 - T)};
    }
  });
  return img;
}

}  // namespace farm
