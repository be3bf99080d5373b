# Scene effects (docs/effects.md): meshes, the Embree surface query, clipping,
# lights and shading, the scene's job format; isosurfaces (OpenVDB); overlays
# (FreeType), also end to end through farm-render.
volfarm_test(effects_scene_tests
  SOURCES mesh_file_test.cpp surface_scene_test.cpp clip_region_test.cpp shading_test.cpp scene_job_test.cpp
  LIBS farm_core)

volfarm_test(effects_isosurface_tests SOURCES isosurface_test.cpp surface_frame_test.cpp LIBS farm_isosurface TIMEOUT 300)

volfarm_test(effects_overlay_tests SOURCES overlay_test.cpp time_label_test.cpp LIBS farm_overlay)

volfarm_test(effects_overlay_cli_tests SOURCES overlays_cli_test.cpp LIBS farm_overlay farm_video TIMEOUT 300)
add_dependencies(effects_overlay_cli_tests farm-render)

# The effects in the ray caster's loop: off costs nothing, each changes only its part.
volfarm_test(effects_render_tests SOURCES effects_render_test.cpp LIBS farm_isosurface TIMEOUT 300)
