// Blinn-Phong shading of a straight colour at a point with normal n, for the
// volume (n = the gradient, unnormalised) and for surfaces (n = the hit's
// normal) alike. Two-sided: the normal is turned towards the viewer first, as
// neither a gradient's sign nor a mesh's winding says where the outside is.
//
//   c = clamp01( C (ka + kd max(0, n.l) L) + ks max(0, n.h)^s L )
//
// L the light's radiance, l the direction to it, h = normalize(l + v), v the
// direction to the eye. A zero normal (a flat region) leaves C unshaded. The
// result is clamped per channel so that a premultiplied sample keeps
// colour <= alpha in every partial image (docs/rendering.md).
//
// With the Headlight and the default parameters (ka 0.25, kd 0.65, ks 0.35,
// shininess 24) this is milestone 1's Phong, operation for operation.
#pragma once

#include <cmath>

#include "farm/core/vec.h"
#include "farm/job/scene_spec.h"
#include "farm/shading/light.h"

namespace farm {

struct BlinnPhong {
  float ka = 0.25f, kd = 0.65f, ks = 0.35f, shininess = 24.0f;

  static BlinnPhong of(const LightSpec& spec) { return {spec.ambient, spec.diffuse, spec.specular, spec.shininess}; }

  // `visibility` in [0, 1] scales what comes from the light (shadows); ambient stays.
  template <class Light>
  Color shade(Color c, Vec3f n, Vec3f rayDir, const Light& light, float visibility = 1.0f) const {
    const float g = length(n);
    if (!(g > 1e-12f)) return c;  // no normal: leave the colour as it is
    float ndl, ndh;
    if constexpr (Light::kAtEye) {
      ndl = std::fabs(dot(n, rayDir)) / g;  // l = v = h = -rayDir, two-sided
      ndh = ndl;
    } else {
      const Vec3f v = -rayDir, l = light.toLight(rayDir);
      const Vec3f nf = (dot(n, v) < 0 ? -n : n) / g;  // towards the viewer
      ndl = std::fmax(0.0f, dot(nf, l));
      ndh = ndl > 0 ? std::fmax(0.0f, dot(nf, normalize(l + v))) : 0.0f;
    }
    const Color L = light.radiance * visibility;
    const float spec = ks * std::pow(ndh, shininess);
    return {clamp01(c.r * (ka + kd * ndl * L.r) + spec * L.r), clamp01(c.g * (ka + kd * ndl * L.g) + spec * L.g),
            clamp01(c.b * (ka + kd * ndl * L.b) + spec * L.b)};
  }
};

}  // namespace farm
