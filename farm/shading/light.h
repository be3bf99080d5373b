// The lights of a scene as small value types (after pbrt-v4): the ray caster
// is a template over the light, so the inner loop has no branch on its kind.
//
// Both give, for a ray direction, the unit direction towards the light and
// the light's radiance (colour times intensity). Directions are world space.
#pragma once

#include "farm/core/vec.h"
#include "farm/job/scene_spec.h"

namespace farm {

// The light at the eye (milestone 1's shading): it always comes from where
// the ray comes from, so light, view and half vector coincide.
struct Headlight {
  static constexpr bool kAtEye = true;
  Color radiance{1, 1, 1};
  Vec3f toLight(Vec3f rayDir) const { return -rayDir; }
};

// A light fixed to the scene, infinitely far away (OSPRay's distant light,
// ParaView's scene light), shining along `direction`.
struct DirectionalLight {
  static constexpr bool kAtEye = false;
  Color radiance{1, 1, 1};
  Vec3f towards{0, 0, 1};  // unit: from the scene towards the light (= -direction of travel)
  Vec3f toLight(Vec3f) const { return towards; }
};

Headlight headlightOf(const LightSpec& spec);
// spec.direction is the direction the light travels (need not be unit, must not be 0).
DirectionalLight directionalLightOf(const LightSpec& spec);

}  // namespace farm
