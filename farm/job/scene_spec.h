// What a job's <scene> and <overlays> declare (docs/job-format.md, docs/effects.md),
// as plain values. Every part is opt-in: a default SceneSpec / OverlaySpec
// declares nothing, and then no effect of it exists in the frame pipeline.
//
// Positions are given in one of three coordinate systems of the volume
// (SceneCoordinates); farm/scene/scene_coordinates.h converts them.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "farm/core/vec.h"

namespace farm {

// index: voxel (i, j, k) at (i, j, k), the volume spans [0, dims - 1];
// world: the cameras' space, index * spacing centred at the origin;
// unit:  [0, 1]^3 over the volume's box (0 = voxel 0, 1 = voxel dims - 1).
enum class SceneCoordinates { Index, World, Unit };

struct IsosurfaceSpec {
  double value = 0;         // in data units, or in [0, 1] when `normalized`
  bool normalized = false;  // value is normalised by the dataset's value range
  Color color{0.85f, 0.85f, 0.85f};
  float opacity = 1;        // of one crossing of the surface
  int line = 0;             // where it stood in the job file
};

struct MeshSpec {
  std::string path;   // as written in the job
  std::string file;   // resolved against the job file's folder
  Color color{0.8f, 0.8f, 0.8f};
  float opacity = 1;
  SceneCoordinates coordinates = SceneCoordinates::Index;
  int line = 0;
};

// The volume's bounding box drawn as thin tubes.
struct OutlineSpec {
  Color color{1, 1, 1};
  float opacity = 1;
  float radius = 0;  // tube radius in voxels (of the smallest spacing); 0: automatic
  int line = 0;
};

enum class LightKind { Headlight, Scene };

// One light and the Blinn-Phong parameters of everything it shades. The
// defaults are the headlight of milestone 1 (docs/rendering.md).
struct LightSpec {
  LightKind kind = LightKind::Headlight;
  Vec3f direction{0, 0, -1};  // scene light: the direction the light travels, world axes (unit after parsing)
  Color color{1, 1, 1};
  float intensity = 1;
  float ambient = 0.25f, diffuse = 0.65f, specular = 0.35f, shininess = 24.0f;
  int line = 0;  // 0: not declared (the default headlight)
};

// Volumetric shadows from the scene light.
struct ShadowSpec {
  float step = 1;  // shadow-ray step in voxels (of the smallest spacing)
  int line = 0;
};

// Keeps the half-space the normal points into: dot(normal, p - origin) >= 0.
struct ClipPlaneSpec {
  Vec3f origin, normal;
  SceneCoordinates coordinates = SceneCoordinates::Index;
  int line = 0;
};

// Removes what lies inside the box.
struct CutAwaySpec {
  Vec3f min, max;
  SceneCoordinates coordinates = SceneCoordinates::Index;
  int line = 0;
};

struct SceneSpec {
  std::vector<IsosurfaceSpec> isosurfaces;
  std::vector<MeshSpec> meshes;
  std::optional<OutlineSpec> outline;
  LightSpec light;
  std::optional<ShadowSpec> shadows;
  std::vector<ClipPlaneSpec> clipPlanes;
  std::vector<CutAwaySpec> cutAways;
  int line = 0;  // of <scene>, 0 when the job has none

  bool hasSurfaces() const { return !isosurfaces.empty() || !meshes.empty() || outline.has_value(); }
  bool hasClipping() const { return !clipPlanes.empty() || !cutAways.empty(); }
};

enum class OverlayPosition { UpperLeft, UpperCenter, UpperRight, LowerLeft, LowerCenter, LowerRight };

// Text height as a fraction of the frame height, never below kMinTextPixels.
struct TextStyle {
  float size = 0.035f;
  Color color{1, 1, 1};
  bool shadow = true;  // a dark drop shadow, readable on light and dark images
};

struct TitleOverlaySpec {
  std::string text;  // "" in the job: the job's name
  OverlayPosition position = OverlayPosition::UpperCenter;
  TextStyle style;
  int line = 0;
};

// "t = {time:.2f} s": {step} the nearest time step, {time} the physical time
// time-start + time-per-step * (fractional step), {time:.Nf} with N decimals,
// {frame} the frame number; {{ and }} are braces (farm/scene/time_label.h).
struct TimeLabelSpec {
  std::string format = "t = {time:.2f}";
  double timeStart = 0, timePerStep = 1;
  OverlayPosition position = OverlayPosition::UpperLeft;
  TextStyle style;
  int line = 0;
};

// The colour legend of the frame's transfer function: the colour ramp, the
// opacity curve above it, the value range in data units.
struct LegendSpec {
  OverlayPosition position = OverlayPosition::LowerRight;
  bool vertical = true;
  std::string title;     // "" : the dataset's name
  float length = 0.4f;   // of the frame's height (vertical) or width (horizontal)
  bool opacity = true;   // draw the opacity curve beside the colours
  TextStyle style;
  int line = 0;
};

struct OverlaySpec {
  std::optional<TitleOverlaySpec> title;
  std::optional<TimeLabelSpec> timeLabel;
  std::optional<LegendSpec> legend;
  int line = 0;  // of <overlays>

  bool any() const { return title || timeLabel || legend; }
};

constexpr int kMinTextPixels = 12;

const char* toString(SceneCoordinates c);
const char* toString(OverlayPosition p);

}  // namespace farm
