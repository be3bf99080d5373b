// Conversions between orbit angles and directions on the unit sphere, and
// angle arithmetic along the shorter arc. Same convention as farm/render/camera.h:
// zenith from +Z, azimuth about +Z from +X, both in degrees.
#pragma once

#include "farm/core/vec.h"
#include "farm/render/camera.h"

namespace farm {

// (wrapAzimuth, into [0, 360), is camera.h's.)
// b - a along the shorter arc, in (-180, 180]; 350 -> 10 is +20.
float shortestAzimuthDelta(float a, float b);
// From a towards b along the shorter arc.
float lerpAzimuth(float a, float b, float t);
// Roll from a towards b along the shorter arc, in (-180, 180].
float lerpRoll(float a, float b, float t);

Vec3f orbitDirection(float azimuthDeg, float zenithDeg);
// Angles of a (not necessarily unit) position. Where the azimuth is undefined
// (on the Z axis) it keeps `previous.azimuth`; at the centre both angles are
// kept. Always finite. Zoom is not touched.
OrbitView anglesOf(Vec3f position, const OrbitView& previous);
// The view from `position` (angles as anglesOf) whose picture has `up` as its
// up: the roll, in (-180, 180], that turns the upright frame there onto `up`
// (projected across the viewing direction). Zoom is kept from `previous`.
OrbitView viewWithUp(Vec3f position, Vec3f up, const OrbitView& previous);

}  // namespace farm
