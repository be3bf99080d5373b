# The explorer page in a real browser (Debian's chromium + chromium-driver,
# driven by python3-selenium; headless). Each suite renders its own small
# sample set, serves it with farm-client view and, for the farm suite, starts
# a farm-scheduler on loopback. /usr/bin/python3: Debian's, which has selenium.

# The farm's own interpolation of a video job as JSON, to compare the page's
# path preview with (workflow_test.py).
volfarm_test_executable(explorer_frame_path frame_path.cpp)
target_link_libraries(explorer_frame_path PRIVATE farm_animation nlohmann_json::nlohmann_json)
set(VOLFARM_EXPLORER_TESTS
  explore_test.Explore             300
  keyframes_test.Keyframes         420
  farm_test.WithAFarm              600
  farm_test.WithoutAFarm           240
  layout_test.Layout               600
  context_test.Context             240
  context_test.ASetWrittenBefore   120
  workflow_test.Workflow           480
  workflow_test.Problems           240
  fidelity_test.Fidelity           900
  render_view_test.RenderView      600
  render_view_test.RenderViewWithoutAFarm 240)
list(LENGTH VOLFARM_EXPLORER_TESTS n)
math(EXPR last "${n} - 1")
foreach(i RANGE 0 ${last} 2)
  math(EXPR j "${i} + 1")
  list(GET VOLFARM_EXPLORER_TESTS ${i} suite)
  list(GET VOLFARM_EXPLORER_TESTS ${j} timeout)
  add_test(NAME explorer.${suite} COMMAND /usr/bin/python3 -m unittest -v ${suite}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  # Not beside the simulated cluster's tests: their veths and bridges change
  # the host's network, and Chromium then fails its page loads
  # (net::ERR_NETWORK_CHANGED).
  set_tests_properties(explorer.${suite} PROPERTIES TIMEOUT ${timeout} RESOURCE_LOCK volfarm_cluster
    ENVIRONMENT "VOLFARM_BINARY_DIR=${PROJECT_BINARY_DIR};VOLFARM_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()
