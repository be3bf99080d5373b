# worker/: distributed execution of one job over MPI, a thin layer on farm/.
#   decomposition/  k-d split of the bricks into one box per rank
#   compositing/    sort-last compositing strategies (IceT-style table), wire format, cost model
#   groups/         render groups, the frame queue, the group's frame renderer
#   jobs/           the image, video and samples jobs on render groups
#   report/         rank 0's reports to farm-scheduler (ZeroMQ, protobuf; no MPI in that thread)
#   run/            rank-failure handling, task options and the farm-render program
#   serve/          farm-render --serve: a warm session that keeps its ranks and volumes, task after task
set(worker_parts decomposition compositing groups jobs report run serve)
set(worker_sources)
foreach(part ${worker_parts})
  file(GLOB part_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/*.cpp)
  list(APPEND worker_sources ${part_sources})
endforeach()
list(REMOVE_ITEM worker_sources ${CMAKE_CURRENT_SOURCE_DIR}/run/farm_render_main.cpp)
add_library(volfarm_worker STATIC ${worker_sources})
target_include_directories(volfarm_worker PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(volfarm_worker PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(volfarm_worker PUBLIC farm MPI::MPI_CXX volfarm_wire CLI11::CLI11)

add_executable(farm-render run/farm_render_main.cpp)
target_compile_options(farm-render PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(farm-render PRIVATE volfarm_worker CLI11::CLI11)
