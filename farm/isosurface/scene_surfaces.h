// The surfaces a job's <scene> declares, assembled into the SurfaceScene of a
// frame: the meshes and the outline once per job, the isosurfaces once per
// time step (from the renderer's loaded region of that step), cached for the
// last two steps like the volume's time steps. One SceneSurfaces per renderer
// (a rank of a render group), so every step is extracted once per group rank.
//
// It lives beside the isosurface extraction (farm_isosurface, the OpenVDB
// library); the query side, SurfaceScene, is in farm_core with the ray caster.
#pragma once

#include <list>
#include <memory>
#include <optional>
#include <utility>

#include "farm/job/scene_spec.h"
#include "farm/surfaces/surface_scene.h"
#include "farm/volume/brick_volume.h"

namespace farm {

class SceneSurfaces {
 public:
  // Reads the meshes (MeshFileError on a bad file) and makes the outline.
  // `cull` (world space) limits what is built to what a renderer can hit.
  SceneSurfaces(const SceneSpec& scene, const VolumeInfo& info, std::optional<Bounds3f> cull = {});

  bool declared() const { return declared_; }  // false: no surface at all, never a scene
  bool perStep() const { return !isoValues_.empty(); }

  // The scene of time step `step`, whose voxels `volume` holds (a renderer's
  // loaded region). Null when the job declares no surface. Built once per step
  // while it is cached (the last two steps asked for).
  std::shared_ptr<const SurfaceScene> forStep(int step, const BrickVolume& volume);

  int scenesBuilt() const { return built_; }   // the proof: once per step, not per frame

 private:
  std::shared_ptr<const SurfaceScene> build(const BrickVolume* volume) const;

  SceneSpec scene_;
  VolumeInfo info_;
  SurfaceSceneOptions options_;
  bool declared_ = false;
  std::vector<Surface> fixed_;  // meshes and outline, shared by every step
  std::vector<float> isoValues_;  // in data units, in the order of the job's <isosurface> elements
  std::shared_ptr<const SurfaceScene> fixedScene_;  // when no isosurface: the one scene of the job
  std::list<std::pair<int, std::shared_ptr<const SurfaceScene>>> cache_;
  int built_ = 0;
};

// An isosurface's value in data units (normalised values scaled by the range).
float isoValueOf(const IsosurfaceSpec& iso, const VolumeInfo& info);
// The outline's tube radius in world units: radius voxels, or 0.2 % of the
// volume's diagonal (at least half a voxel) when the job leaves it at 0.
float outlineRadius(const OutlineSpec& outline, const VolumeInfo& info);

}  // namespace farm
