#include "farm/isosurface/scene_surfaces.h"

#include <spdlog/spdlog.h>


#include "farm/isosurface/isosurface.h"
#include "farm/scene/scene_coordinates.h"
#include "farm/surfaces/mesh_file.h"

namespace farm {

float isoValueOf(const IsosurfaceSpec& iso, const VolumeInfo& info) {
  return iso.normalized ? float(info.valueMin + iso.value * (double(info.valueMax) - info.valueMin)) : float(iso.value);
}

float outlineRadius(const OutlineSpec& outline, const VolumeInfo& info) {
  const float voxel = info.unitLength();
  if (outline.radius > 0) return outline.radius * voxel;
  return std::max(0.5f * voxel, 0.002f * length(info.worldBounds().extent()));
}

SceneSurfaces::SceneSurfaces(const SceneSpec& scene, const VolumeInfo& info, std::optional<Bounds3f> cull)
    : scene_(scene), info_(info) {
  declared_ = scene.hasSurfaces();
  options_.clip = ClipRegion::fromScene(scene, info);
  options_.frame = IndexToWorld::of(info);
  options_.cull = cull;
  for (const MeshSpec& m : scene.meshes) {
    auto mesh = std::make_shared<TriangleMesh>(readMeshFile(m.file));
    const IndexToWorld w = IndexToWorld::of(info);
    const SceneCoordinates from = m.coordinates;
    mesh->transform([&](Vec3f p) { return w.point(toIndexPoint(p, from, info)); },
                    [&](Vec3f n) { return w.normal(toIndexNormal(n, from, info)); });
    spdlog::debug("mesh {}: {} triangles, world bounds {}", m.path, mesh->triangles.size(), mesh->bounds().toString());
    fixed_.push_back({mesh, nullptr, m.color, m.opacity, true, "mesh " + m.path});
  }
  if (scene.outline) {
    auto tubes = std::make_shared<TubeSet>(boxOutline(info.worldBounds(), outlineRadius(*scene.outline, info)));
    fixed_.push_back({nullptr, tubes, scene.outline->color, scene.outline->opacity, false, "outline"});
  }
  for (const IsosurfaceSpec& iso : scene.isosurfaces) isoValues_.push_back(isoValueOf(iso, info));
}

std::shared_ptr<const SurfaceScene> SceneSurfaces::build(const BrickVolume* volume) const {
  std::vector<Surface> surfaces = fixed_;
  if (volume) {
    std::vector<TriangleMesh> meshes = extractIsosurfaces(*volume, isoValues_);
    for (size_t i = 0; i < meshes.size(); ++i) {
      const IsosurfaceSpec& iso = scene_.isosurfaces[i];
      surfaces.push_back({std::make_shared<TriangleMesh>(std::move(meshes[i])), nullptr, iso.color, iso.opacity, true,
                          "isosurface " + std::to_string(isoValues_[i])});
    }
  }
  return std::make_shared<SurfaceScene>(std::move(surfaces), options_);
}

std::shared_ptr<const SurfaceScene> SceneSurfaces::forStep(int step, const BrickVolume& volume) {
  if (!declared_) return nullptr;
  auto done = [&](std::shared_ptr<const SurfaceScene> s) {
    ++built_;
    spdlog::debug("surfaces of step {}: {} primitives, {:.1f} MB", step, s->primitives(), s->memoryBytes() / 1e6);
    return s;
  };
  if (!perStep()) {
    if (!fixedScene_) fixedScene_ = done(build(nullptr));
    return fixedScene_;
  }
  for (auto it = cache_.begin(); it != cache_.end(); ++it)
    if (it->first == step) {
      cache_.splice(cache_.begin(), cache_, it);
      return cache_.front().second;
    }
  cache_.emplace_front(step, done(build(&volume)));
  while (cache_.size() > 2) cache_.pop_back();
  return cache_.front().second;
}

}  // namespace farm
