#include "farm/shading/light.h"

#include <stdexcept>

namespace farm {

Headlight headlightOf(const LightSpec& spec) { return {spec.color * spec.intensity}; }

DirectionalLight directionalLightOf(const LightSpec& spec) {
  const Vec3f d = normalize(spec.direction);
  if (!(length(d) > 0)) throw std::invalid_argument("a scene light needs a direction that is not zero");
  return {spec.color * spec.intensity, -d};
}

}  // namespace farm
