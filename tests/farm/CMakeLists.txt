volfarm_test(farm_core_tests
  SOURCES camera_test.cpp classification_test.cpp face_sampling_test.cpp opacity_test.cpp invariants_test.cpp
          transfer_test.cpp marschner_lobb_test.cpp bricks_test.cpp job_parser_test.cpp output_check_test.cpp
          progress_test.cpp partial_image_test.cpp fnv1a_test.cpp test_scenes.cpp
  LIBS farm_core farm_samples)

volfarm_test(farm_render_cli_tests SOURCES farm_render_cli_test.cpp LIBS farm_core TIMEOUT 300)
add_dependencies(farm_render_cli_tests farm-render)

# The SIMD packet marcher against the scalar reference (a .vdb import too: farm_io).
volfarm_test(farm_packet_tests SOURCES packet_marcher_test.cpp gradient_test.cpp test_scenes.cpp LIBS farm_core farm_io)
# Every width of the inner loop against an independent march in double (isosurfaces: farm_isosurface).
volfarm_test(farm_reference_tests SOURCES reference_march_test.cpp test_scenes.cpp LIBS farm_isosurface TIMEOUT 300)
# The same against the double march with the CPU's targets hidden (the static
# target's reference only: what a CPU without SSE4 runs).
volfarm_test_executable(farm_reference_tests_static reference_march_test.cpp test_scenes.cpp static_target_main.cpp)
target_link_libraries(farm_reference_tests_static PRIVATE farm_isosurface GTest::gtest)
gtest_discover_tests(farm_reference_tests_static TEST_PREFIX "StaticTarget." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
