# GoogleTest suites under CTest. One folder per part of the tree; each adds its
# suites with volfarm_test() and its multi-rank suites with volfarm_mpi_test().

set(VOLFARM_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)

# A test executable that knows where the sources, the test data and the built
# programs are.
function(volfarm_test_executable name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE ${VOLFARM_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    VOLFARM_TEST_DATA="${VOLFARM_TEST_DATA}"
    VOLFARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    VOLFARM_BINARY_DIR="${PROJECT_BINARY_DIR}")
endfunction()

# volfarm_test(NAME SOURCES a.cpp ... LIBS lib ... [TIMEOUT s])
function(volfarm_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  volfarm_test_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${ARG_TIMEOUT})
endfunction()

# volfarm_mpi_test(NAME NP n SOURCES ... LIBS ... [TIMEOUT s])
# One CTest entry that runs the whole GoogleTest binary under mpirun -np n.
# Runs as root (CI) and oversubscribes past the 2 cores.
function(volfarm_mpi_test name)
  cmake_parse_arguments(ARG "" "NP;TIMEOUT;TARGET" "SOURCES;LIBS;ARGS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 180)
  endif()
  if(NOT ARG_TARGET)
    set(ARG_TARGET ${name})
    volfarm_test_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest)
  endif()
  add_test(NAME ${name}_np${ARG_NP}
    COMMAND ${MPIEXEC_EXECUTABLE} --allow-run-as-root --oversubscribe ${MPIEXEC_NUMPROC_FLAG} ${ARG_NP}
            $<TARGET_FILE:${ARG_TARGET}> ${ARG_ARGS})
  set_tests_properties(${name}_np${ARG_NP} PROPERTIES TIMEOUT ${ARG_TIMEOUT}
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
endfunction()

foreach(part farm accuracy io animation video samples worker tools effects scheduler slurm cluster explorer install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
