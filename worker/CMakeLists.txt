# worker/: distributed execution of one job over MPI: decomposition, sort-last
# compositing, render groups and the farm-render program. A thin layer on farm/.
file(GLOB worker_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM worker_sources ${CMAKE_CURRENT_SOURCE_DIR}/farm_render_main.cpp)
add_library(volfarm_worker STATIC ${worker_sources})
target_include_directories(volfarm_worker PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(volfarm_worker PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(volfarm_worker PUBLIC farm MPI::MPI_CXX)

add_executable(farm-render farm_render_main.cpp)
target_compile_options(farm-render PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(farm-render PRIVATE volfarm_worker CLI11::CLI11)
