# client/: farm-client, thin: farm's job parser (to check a job before it is
# sent), ZeroMQ and protobuf through proto/. No rendering code.
add_library(volfarm_client STATIC client_config.cpp connection.cpp commands.cpp)
target_include_directories(volfarm_client PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(volfarm_client PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(volfarm_client PUBLIC farm_core volfarm_wire CLI11::CLI11)

add_executable(farm-client farm_client_main.cpp)
target_compile_options(farm-client PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(farm-client PRIVATE volfarm_client)
