// Conversions between orbit angles and directions on the unit sphere, and
// angle arithmetic along the shorter arc. Same convention as farm/render/camera.h:
// zenith from +Z, azimuth about +Z from +X, both in degrees.
#pragma once

#include "farm/core/vec.h"
#include "farm/render/camera.h"

namespace farm {

// Into [0, 360).
float wrapAzimuth(float degrees);
// b - a along the shorter arc, in (-180, 180]; 350 -> 10 is +20.
float shortestAzimuthDelta(float a, float b);
// From a towards b along the shorter arc.
float lerpAzimuth(float a, float b, float t);

Vec3f orbitDirection(float azimuthDeg, float zenithDeg);
// Angles of a (not necessarily unit) position. Where the azimuth is undefined
// (on the Z axis) it keeps `previous.azimuth`; at the centre both angles are
// kept. Always finite. Zoom is not touched.
OrbitView anglesOf(Vec3f position, const OrbitView& previous);

}  // namespace farm
