# scheduler/: farm-scheduler. Uses farm/ for the job model only (parsing, and
# the pure functions that count a job's frames and views), ZeroMQ and
# protobuf through proto/, SQLite for the queue.
file(GLOB scheduler_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM scheduler_sources ${CMAKE_CURRENT_SOURCE_DIR}/farm_scheduler_main.cpp)
add_library(volfarm_scheduler STATIC ${scheduler_sources})
target_include_directories(volfarm_scheduler PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(volfarm_scheduler PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(volfarm_scheduler PUBLIC farm_core farm_animation farm_samples farm_accuracy volfarm_wire SQLite::SQLite3
                      CLI11::CLI11 spdlog::spdlog)

add_executable(farm-scheduler farm_scheduler_main.cpp)
target_compile_options(farm-scheduler PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(farm-scheduler PRIVATE volfarm_scheduler)
