# Several nodes on one machine: a simulated cluster (deploy/slurm/local-cluster.sh
# up --nodes 3; shared/STACK.md) comes up as a CTest fixture before these tests
# and goes down after them. Its state lives in this build tree, and every name it
# takes is derived from that folder, so two build trees' suites run side by side.
# Without root or namespaces the fixture says why and the tests skip.
# The tests take the cluster one at a time (RESOURCE_LOCK): some of them fail
# and heal its nodes. Its coming up and going down hold the lock too, and so do
# the explorer's browser tests, which a change of the host's links breaks.
set(VOLFARM_CLUSTER_DIR ${CMAKE_CURRENT_BINARY_DIR}/cluster)
set(VOLFARM_CLUSTER_ENV "VOLFARM_SLURM_DIR=${VOLFARM_CLUSTER_DIR};VOLFARM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
add_test(NAME cluster_up COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster_fixture.sh up --nodes 3 --cpus 2
         --slurmd-timeout 5 --share ${PROJECT_BINARY_DIR} --share ${PROJECT_SOURCE_DIR})
add_test(NAME cluster_down COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster_fixture.sh down)
set_tests_properties(cluster_up PROPERTIES FIXTURES_SETUP volfarm_cluster RESOURCE_LOCK volfarm_cluster TIMEOUT 60 ENVIRONMENT "${VOLFARM_CLUSTER_ENV}")
set_tests_properties(cluster_down PROPERTIES FIXTURES_CLEANUP volfarm_cluster RESOURCE_LOCK volfarm_cluster TIMEOUT 60 ENVIRONMENT "${VOLFARM_CLUSTER_ENV}")

# volfarm_cluster_mpi_test(NAME HOSTS TARGET [ARGS...]): TARGET under mpirun on
# the simulated nodes, one rank per slot of HOSTS (node1:2,node2:2).
function(volfarm_cluster_mpi_test name hosts target)
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/on_cluster.sh ${hosts} $<TARGET_FILE:${target}> ${ARGN})
  set_tests_properties(${name} PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77 FIXTURES_REQUIRED volfarm_cluster
                       RESOURCE_LOCK volfarm_cluster ENVIRONMENT "${VOLFARM_CLUSTER_ENV}")
endfunction()

volfarm_test_executable(cluster_node_identity_mpi node_identity_mpi_test.cpp ${PROJECT_SOURCE_DIR}/tests/worker/mpi_test_main.cpp)
target_link_libraries(cluster_node_identity_mpi PRIVATE MPI::MPI_CXX GTest::gtest)
target_include_directories(cluster_node_identity_mpi PRIVATE ${PROJECT_SOURCE_DIR})
volfarm_cluster_mpi_test(cluster_node_identity_2x2 node1:2,node2:2 cluster_node_identity_mpi --expect-nodes=2)
volfarm_cluster_mpi_test(cluster_node_identity_3x1 node1:1,node2:1,node3:1 cluster_node_identity_mpi --expect-nodes=3)

# Compositing across nodes: every strategy against the serial "over" (and
# "auto" in two levels: shared memory within each node, messages between),
# then whole frames of FrameRenderer against one rank within 1/255, on 2 nodes
# x 1 rank, 2 x 2 and 3 x 1 (and an uneven 2 + 1 for the compositor).
foreach(layout 2x1:node1:1,node2:1 2x2:node1:2,node2:2 3x1:node1:1,node2:1,node3:1 2+1:node1:2,node2:1)
  string(REPLACE ":" ";" parts ${layout})
  list(GET parts 0 name)
  list(SUBLIST parts 1 -1 hostparts)
  string(REPLACE ";" ":" hosts "${hostparts}")
  volfarm_cluster_mpi_test(cluster_compositing_${name} ${hosts} worker_compositing_mpi)
  # Every dataset and effect on 2 x 2; the other cases (every strategy, a .vdb, thin slabs, scene
  # effects, per-view splits at every budget) on every layout.
  if(name STREQUAL "2x2")
    volfarm_cluster_mpi_test(cluster_distributed_render_${name} ${hosts} worker_distributed_render_mpi)
  elseif(NOT name STREQUAL "2+1")
    volfarm_cluster_mpi_test(cluster_distributed_render_${name} ${hosts} worker_distributed_render_mpi
                             --gtest_filter=-*EveryDatasetMatchesOneRank*)
  endif()
endforeach()

# The farm's programs on the nodes (mpirun, farm-scheduler, Slurm): each test
# case a process of its own, under the fixture, one at a time.
volfarm_test_executable(cluster_tests farm_render_nodes_test.cpp scheduler_nodes_test.cpp)
target_link_libraries(cluster_tests PRIVATE farm SQLite::SQLite3 GTest::gtest_main)
target_include_directories(cluster_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(cluster_tests PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")
add_dependencies(cluster_tests farm-scheduler farm-client farm-render farm-assemble)
gtest_discover_tests(cluster_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300
  FIXTURES_REQUIRED volfarm_cluster RESOURCE_LOCK volfarm_cluster
  ENVIRONMENT "VOLFARM_SLURM_DIR=${VOLFARM_CLUSTER_DIR}")
