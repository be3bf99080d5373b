# libFuzzer targets, built with clang++-15 -fsanitize=fuzzer,address,undefined
# by the `fuzz` preset (cmake --preset fuzz; the top-level CMakeLists.txt then
# builds only this folder). Each target runs for VOLFARM_FUZZ_SECONDS under
# CTest (ctest --preset fuzz) and fails on any crash. See fuzz/README.md.

find_package(pugixml CONFIG REQUIRED)
find_package(ZLIB REQUIRED)

set(VOLFARM_FUZZ_SECONDS 60 CACHE STRING "seconds each fuzz target runs under CTest")
set(VOLFARM_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
set(VOLFARM_TEST_DATA ${PROJECT_SOURCE_DIR}/tests/data)

# A small static library of volfarm sources (paths relative to the repository),
# instrumented for coverage, so that a target links only what it reaches.
function(volfarm_fuzz_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  list(TRANSFORM ARG_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/)
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PUBLIC -g -O1 ${VOLFARM_FUZZ_SANITIZERS} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
endfunction()

# volfarm_fuzzer(NAME LIBS lib... SEEDS folder... [DICT file] [ENV VAR=value...])
# Builds fuzz_NAME from targets/NAME.cpp and adds the CTest entry fuzz_NAME:
# a run of VOLFARM_FUZZ_SECONDS over a fresh corpus seeded from SEEDS (folders
# relative to the repository, e.g. tests/data/fuzz/NAME, which also holds the
# inputs of crashes found before: they are replayed first).
function(volfarm_fuzzer name)
  cmake_parse_arguments(ARG "" "DICT" "LIBS;SEEDS;ENV" ${ARGN})
  add_executable(fuzz_${name} targets/${name}.cpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer ${VOLFARM_FUZZ_SANITIZERS})
  list(TRANSFORM ARG_SEEDS PREPEND ${PROJECT_SOURCE_DIR}/)
  set(dict -)
  if(ARG_DICT)
    set(dict ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_DICT})
  endif()
  add_test(NAME fuzz_${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}> ${VOLFARM_FUZZ_SECONDS}
            ${CMAKE_CURRENT_BINARY_DIR}/runs/${name} ${dict} ${ARG_SEEDS})
  set_tests_properties(fuzz_${name} PROPERTIES TIMEOUT 600 LABELS fuzz ENVIRONMENT "${ARG_ENV}")
endfunction()

# What the targets reach: the job parser; the importers' header and size code.
# The job parser and what it calls: its scene checks (built-in generators,
# clip regions, mesh files, time labels) and the data-root confinement.
set(VOLFARM_FUZZ_JOB_SOURCES
  farm/job/job_parser.cpp farm/job/job_spec.cpp farm/job/scene_check.cpp farm/job/scene_spec.cpp
  farm/core/time_series.cpp farm/core/path_confinement.cpp farm/core/to_string.cpp
  farm/transfer/transfer_function.cpp farm/scene/time_label.cpp farm/scene/clip_region.cpp
  farm/scene/scene_coordinates.cpp farm/surfaces/mesh_file.cpp farm/surfaces/obj_reader.cpp farm/surfaces/ply_reader.cpp
  farm/surfaces/triangle_mesh.cpp
  farm/volume/generators.cpp farm/volume/volume_source.cpp farm/volume/brick_volume.cpp farm/volume/gradient_bricks.cpp farm/volume/pool_memory.cpp farm/core/huge_page_memory.cpp)
find_package(TBB CONFIG REQUIRED)
volfarm_fuzz_library(fuzz_job SOURCES ${VOLFARM_FUZZ_JOB_SOURCES} DEPS pugixml::pugixml TBB::tbb)
volfarm_fuzz_library(fuzz_importers
  SOURCES farm/io/nrrd_reader.cpp farm/io/nifti_reader.cpp farm/io/raw_reader.cpp farm/io/sample_type.cpp
          farm/io/file_bytes.cpp farm/core/to_string.cpp farm/core/bounded_text.cpp
  DEPS ZLIB::ZLIB)

# The .vdb reader: OpenVDB (not instrumented) behind the layout check, and the brick loading.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
volfarm_fuzz_library(fuzz_vdb
  SOURCES farm/io/vdb_info.cpp farm/io/vdb_leaf_reader.cpp farm/io/vdb_loader.cpp farm/io/vdb_layout.cpp farm/io/mapped_pages.cpp farm/core/bounded_text.cpp
          farm/volume/brick_volume.cpp farm/volume/gradient_bricks.cpp farm/volume/pool_memory.cpp farm/core/huge_page_memory.cpp farm/core/to_string.cpp
  DEPS OpenVDB::openvdb TBB::tbb)

# One line per target.
volfarm_fuzzer(job_xml      LIBS fuzz_job       SEEDS tests/data/fuzz/job_xml tests/data/bad examples DICT dicts/job_xml.dict)
volfarm_fuzzer(nrrd_header  LIBS fuzz_importers SEEDS tests/data/fuzz/nrrd_header tests/data/import DICT dicts/nrrd.dict)
volfarm_fuzzer(nifti_header LIBS fuzz_importers SEEDS tests/data/fuzz/nifti_header tests/data/import)
volfarm_fuzzer(raw_size     LIBS fuzz_importers SEEDS tests/data/fuzz/raw_size)
volfarm_fuzzer(vdb_file     LIBS fuzz_vdb       SEEDS tests/data/fuzz/vdb_file
               ENV LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_openvdb.supp)
include(scheduler_messages.cmake)  # farm-scheduler message handling
