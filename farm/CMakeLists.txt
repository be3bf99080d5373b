# farm/: the core library. No MPI, no ZeroMQ (docs/design.md).
# One static library per concept folder, so the heavy headers (OpenVDB in
# io/vdb_grid.h and the four io/vdb_*.cpp that include it, and isosurface/, FFmpeg in video/, Embree in
# render/brick_intervals.cpp and surfaces/surface_scene.cpp) stay in few
# translation units.

function(volfarm_library name)
  cmake_parse_arguments(ARG "" "" "DIRS;DEPS" ${ARGN})
  set(srcs)
  foreach(d ${ARG_DIRS})
    file(GLOB dsrcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/*.cpp)
    list(APPEND srcs ${dsrcs})
  endforeach()
  if(NOT srcs)  # a concept folder not written yet
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${ARG_DEPS})
    return()
  endif()
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${VOLFARM_WARNINGS})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
endfunction()

# Value types, images and their files, volumes, transfer functions, the ray caster, job XML,
# and what the ray caster takes of a scene: lights and shading, clipping, surfaces through
# Embree (Embree only in render/brick_intervals.cpp and surfaces/surface_scene.cpp).
volfarm_library(farm_core
  DIRS core image volume transfer render job shading scene surfaces
  DEPS TBB::tbb spdlog::spdlog pugixml::pugixml libjpeg-turbo::turbojpeg PNG::PNG embree)

# The version (farm/core/version.h): the project version on one file, the git
# description in a translation unit generated at every build and rewritten only
# when it changes (cmake/GitDescription.cmake), so a commit relinks, no more.
set_source_files_properties(core/version.cpp PROPERTIES COMPILE_DEFINITIONS VOLFARM_PROJECT_VERSION="${PROJECT_VERSION}")
set(git_description_cpp ${CMAKE_CURRENT_BINARY_DIR}/core/git_description.cpp)
add_custom_target(volfarm_git_description
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${git_description_cpp}
          -P ${PROJECT_SOURCE_DIR}/cmake/GitDescription.cmake
  BYPRODUCTS ${git_description_cpp} COMMENT "" VERBATIM)
target_sources(farm_core PRIVATE ${git_description_cpp})
add_dependencies(farm_core volfarm_git_description)

# The inner loop is compiled once per instruction set (Highway), one file per
# volume access, and every width must round as the others do: no fused
# multiply-adds the compiler chose. Its debug information (-g, for profiles)
# names paths relative to the source tree, so that an installed farm-render does
# not refer to the tree it was built in. VOLFARM_SIMD_DISABLED (Highway target
# bits, e.g. "HWY_SSE4|HWY_AVX2") leaves targets out of a build to build it
# faster (development only: the tests compare every target this CPU runs).
target_link_libraries(farm_core PRIVATE hwy::hwy)
set(VOLFARM_SIMD_DISABLED "" CACHE STRING "Highway targets left out of the inner loop (development builds)")
file(GLOB volfarm_loop_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/raycaster_simd_*.cpp)
set_source_files_properties(${volfarm_loop_sources} PROPERTIES COMPILE_OPTIONS
  "-ffp-contract=off;-g;-ffile-prefix-map=${PROJECT_SOURCE_DIR}/=")
if(VOLFARM_SIMD_DISABLED)
  set_source_files_properties(${volfarm_loop_sources} PROPERTIES COMPILE_DEFINITIONS
                              "HWY_DISABLED_TARGETS=(HWY_SSSE3|${VOLFARM_SIMD_DISABLED})")
endif()

# OpenVDB files and the importers of raw, NRRD and NIfTI scans.
volfarm_library(farm_io DIRS io DEPS farm_core OpenVDB::openvdb ZLIB::ZLIB)

# Keyframe interpolation: a keyframe list becomes one set of parameters per frame.
volfarm_library(farm_animation DIRS animation DEPS farm_core)

# H.264 / Matroska encoding with subtitle tracks (FFmpeg libraries).
volfarm_library(farm_video DIRS video DEPS farm_core PkgConfig::FFMPEG)

# Sample-image (object movie) layout, packing, manifest and recolouring.
volfarm_library(farm_samples DIRS samples DEPS farm_core libjpeg-turbo::jpeg nlohmann_json::nlohmann_json)
# Strips are written without the RGB -> YCbCr transform (libjpeg's full API),
# so that the three opacity maps of a strip do not leak into each other.

# Isosurfaces (OpenVDB's volume-to-mesh, only in isosurface/isosurface.cpp) and the
# assembly of a scene's surfaces per time step.
volfarm_library(farm_isosurface DIRS isosurface DEPS farm_core OpenVDB::openvdb)

# Overlays burned into frames: text by FreeType in DejaVu Sans, the colour legend.
volfarm_library(farm_overlay DIRS overlay DEPS farm_core Freetype::Freetype)
target_compile_definitions(farm_overlay PRIVATE VOLFARM_FONT_FILE="${VOLFARM_FONT_FILE}")

# Accuracy on request: the error against the converged render, the pilot's
# estimate of every setting, the choice of a target, the check of each frame.
volfarm_library(farm_accuracy DIRS accuracy DEPS farm_core nlohmann_json::nlohmann_json)

# The outputs of a job split into tasks joined into what one run writes: the
# job's video file, video segments, sample sets (farm-assemble, the worker).
volfarm_library(farm_assembly DIRS assembly DEPS farm_animation farm_video farm_samples farm_accuracy)

add_library(farm INTERFACE)
target_link_libraries(farm INTERFACE farm_core farm_io farm_animation farm_video farm_samples
                      farm_isosurface farm_overlay farm_assembly farm_accuracy)
