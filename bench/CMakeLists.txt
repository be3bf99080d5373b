# Benchmarks: programs that print tables (and write CSV and plots), not tests.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${VOLFARM_WARNINGS})
  target_link_libraries(${name} PRIVATE farm volfarm_worker CLI11::CLI11)
  target_compile_definitions(${name} PRIVATE VOLFARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VOLFARM_BINARY_DIR="${PROJECT_BINARY_DIR}")
endforeach()

# The front door's benchmark runs farm-scheduler and farm-render as processes.
target_link_libraries(bench_scheduler PRIVATE SQLite::SQLite3)
add_dependencies(bench_scheduler farm-scheduler farm-client farm-render farm-assemble)
# So does the live preview's.
target_link_libraries(bench_preview PRIVATE SQLite::SQLite3)
add_dependencies(bench_preview farm-scheduler farm-client farm-render)

# The accuracy report's smoke run under CTest (small volumes, seconds): the
# generator of docs/accuracy.md keeps working. The full run is by hand:
#   build/release/bench/bench_accuracy --out docs
if(VOLFARM_BUILD_TESTS)
  enable_testing()
  add_test(NAME bench_accuracy_quick COMMAND bench_accuracy --quick --out ${CMAKE_CURRENT_BINARY_DIR}/accuracy_quick)
  set_tests_properties(bench_accuracy_quick PROPERTIES TIMEOUT 300)
endif()
