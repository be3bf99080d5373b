# client/: farm-client, thin: farm's job parser (to check a job before it is
# sent), ZeroMQ and protobuf through proto/. No rendering code.
add_library(volfarm_client STATIC client_config.cpp connection.cpp commands.cpp view_server.cpp)
target_include_directories(volfarm_client PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(volfarm_client PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(volfarm_client PUBLIC farm_core volfarm_wire CLI11::CLI11
                      PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)

add_executable(farm-client farm_client_main.cpp)
target_compile_options(farm-client PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(farm-client PRIVATE volfarm_client)
# farm-client view serves the page from the source tree (static files, no build step).
target_compile_definitions(farm-client PRIVATE VOLFARM_EXPLORER_DIR="${PROJECT_SOURCE_DIR}/client/explorer")
