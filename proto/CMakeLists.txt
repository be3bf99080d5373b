# proto/: the wire. The protobuf messages (volfarm.proto) and the few helpers
# every end of the wire shares: the version check and size limit on decoding,
# CURVE key files, and the SHA-256 that fetch carries.
add_library(volfarm_wire STATIC wire.cpp curve_keys.cpp file_digest.cpp wake_fd.cpp)
protobuf_generate(TARGET volfarm_wire PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/volfarm.proto
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_sources(volfarm_wire PRIVATE volfarm.proto)
target_include_directories(volfarm_wire PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
target_compile_options(volfarm_wire PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(volfarm_wire PUBLIC protobuf::libprotobuf cppzmq PkgConfig::SODIUM)
