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
# So does its soak (tests/scheduler/farm_soak.h).
target_link_libraries(bench_soak PRIVATE SQLite::SQLite3)
add_dependencies(bench_soak farm-scheduler farm-client farm-render farm-assemble)
target_compile_definitions(bench_soak PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")
target_include_directories(bench_soak PRIVATE ${PROJECT_SOURCE_DIR})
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
  # Its prose is one text, which the committed page must hold as it is.
  add_test(NAME accuracy_docs_text
           COMMAND ${CMAKE_COMMAND} -DTEXT=${CMAKE_CURRENT_SOURCE_DIR}/accuracy_request_text.md
                   -DDOC=${PROJECT_SOURCE_DIR}/docs/accuracy.md -P ${CMAKE_CURRENT_SOURCE_DIR}/docs_hold_text.cmake)
  set_tests_properties(accuracy_docs_text PROPERTIES TIMEOUT 30)
endif()

# The IceT peer (bench/peer/bench_icet_compositing.cpp, docs/scaling.md): built
# only where ParaView's IceT headers and libraries are (Debian's paraview-dev,
# which bench/peer/compare_icet.sh installs; not a dependency of volfarm, so
# deploy/install-deps.sh does not). Nothing installs it.
find_path(ICET_INCLUDE_DIR IceT.h PATH_SUFFIXES paraview-5.11/vtkicet/src/include)
find_library(ICET_CORE_LIBRARY NAMES vtkIceTCore-pv5.11 IceTCore)
find_library(ICET_MPI_LIBRARY NAMES vtkIceTMPI-pv5.11 IceTMPI)
if(ICET_INCLUDE_DIR AND ICET_CORE_LIBRARY AND ICET_MPI_LIBRARY)
  add_executable(bench_icet_compositing ${CMAKE_CURRENT_SOURCE_DIR}/peer/bench_icet_compositing.cpp)
  target_compile_options(bench_icet_compositing PRIVATE ${VOLFARM_WARNINGS})
  target_include_directories(bench_icet_compositing SYSTEM PRIVATE ${ICET_INCLUDE_DIR})
  target_link_libraries(bench_icet_compositing PRIVATE farm volfarm_worker CLI11::CLI11 ${ICET_MPI_LIBRARY} ${ICET_CORE_LIBRARY})
  message(STATUS "IceT found (${ICET_INCLUDE_DIR}): building bench_icet_compositing")
else()
  message(STATUS "IceT not found (Debian's paraview-dev): no bench_icet_compositing")
endif()
