# client/: farm-client, thin: farm's job parser (to check a job before it is
# sent), ZeroMQ and protobuf through proto/. No rendering code.
add_library(volfarm_client STATIC client_config.cpp connection.cpp commands.cpp explorer_location.cpp view_server.cpp)
target_include_directories(volfarm_client PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(volfarm_client PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(volfarm_client PUBLIC farm_core volfarm_wire CLI11::CLI11
                      PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)

add_executable(farm-client farm_client_main.cpp)
target_compile_options(farm-client PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(farm-client PRIVATE volfarm_client)
# farm-client view serves the page (static files, no build step) from where it
# is installed relative to farm-client (bin/ -> share/volfarm/explorer/); in
# the build tree that place is a link to client/explorer/.
file(RELATIVE_PATH explorer_relative ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/volfarm/explorer)
set_source_files_properties(explorer_location.cpp PROPERTIES COMPILE_DEFINITIONS VOLFARM_EXPLORER_RELATIVE="${explorer_relative}")
cmake_path(ABSOLUTE_PATH explorer_relative BASE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} NORMALIZE OUTPUT_VARIABLE explorer_link)
cmake_path(GET explorer_link PARENT_PATH explorer_link_parent)
file(MAKE_DIRECTORY ${explorer_link_parent})
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/explorer ${explorer_link} SYMBOLIC)
