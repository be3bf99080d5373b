# Slurm for real: a single-node cluster (deploy/slurm/local-cluster.sh) comes
# up as a CTest fixture before these tests and goes down after them. Its state
# lives in this build tree and its ports are derived from that folder, so two
# build trees' suites do not collide. Without root or Slurm the fixture says so
# and the tests skip.
set(VOLFARM_SLURM_DIR ${CMAKE_CURRENT_BINARY_DIR}/cluster)
set(fixture ${PROJECT_SOURCE_DIR}/tests/cluster/cluster_fixture.sh)
add_test(NAME slurm_cluster_up COMMAND bash ${fixture} up)
add_test(NAME slurm_cluster_down COMMAND bash ${fixture} down)
set_tests_properties(slurm_cluster_up PROPERTIES FIXTURES_SETUP slurm_cluster TIMEOUT 60
  ENVIRONMENT "VOLFARM_SLURM_DIR=${VOLFARM_SLURM_DIR};VOLFARM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
set_tests_properties(slurm_cluster_down PROPERTIES FIXTURES_CLEANUP slurm_cluster TIMEOUT 60
  ENVIRONMENT "VOLFARM_SLURM_DIR=${VOLFARM_SLURM_DIR};VOLFARM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

volfarm_test_executable(slurm_tests slurm_test.cpp slurm_session_test.cpp)
target_link_libraries(slurm_tests PRIVATE farm SQLite::SQLite3 GTest::gtest_main)
target_include_directories(slurm_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(slurm_tests PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")
add_dependencies(slurm_tests farm-scheduler farm-client farm-render farm-assemble)
gtest_discover_tests(slurm_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300
  FIXTURES_REQUIRED slurm_cluster RESOURCE_LOCK slurm_cluster
  ENVIRONMENT "SLURM_CONF=${VOLFARM_SLURM_DIR}/slurm.conf")
