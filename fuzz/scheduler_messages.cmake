# farm-scheduler's message handling (targets/scheduler_messages.cpp) for the
# fuzz/ infrastructure: include(scheduler_messages.cmake) from
# fuzz/CMakeLists.txt, after volfarm_fuzz_library and volfarm_fuzzer are
# defined. It needs what the scheduler links, without OpenVDB, Embree or MPI:
# the job parser and the job model's counting functions, the accuracy tags
# (output_accuracy.cpp and the settings it names), proto/ (generated
# here with protoc), SQLite, libsodium, spdlog, CLI11's header.
find_package(Protobuf REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(cppzmq CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

volfarm_fuzz_library(fuzz_scheduler
  SOURCES ${VOLFARM_FUZZ_JOB_SOURCES}
          farm/core/atomic_file.cpp farm/animation/keyframe_timeline.cpp farm/samples/sample_layout.cpp
          proto/wire.cpp proto/file_digest.cpp
          scheduler/client_service.cpp scheduler/dispatcher.cpp scheduler/job_store.cpp scheduler/job_intake.cpp
          scheduler/job_plan.cpp scheduler/job_status.cpp scheduler/sqlite_db.cpp scheduler/local_launcher.cpp
          scheduler/process_session.cpp scheduler/host_pool.cpp scheduler/task_accuracy.cpp scheduler/job_previews.cpp
          scheduler/segment_form.cpp scheduler/sessions/session_budget.cpp
          farm/accuracy/output_accuracy.cpp farm/accuracy/quality_setting.cpp farm/accuracy/image_error.cpp farm/image/image.cpp
  DEPS pugixml::pugixml TBB::tbb protobuf::libprotobuf SQLite::SQLite3 spdlog::spdlog CLI11::CLI11 cppzmq PkgConfig::SODIUM)
protobuf_generate(TARGET fuzz_scheduler PROTOS ${PROJECT_SOURCE_DIR}/proto/volfarm.proto
                  IMPORT_DIRS ${PROJECT_SOURCE_DIR}/proto PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/proto)
target_sources(fuzz_scheduler PRIVATE ${PROJECT_SOURCE_DIR}/proto/volfarm.proto)
target_include_directories(fuzz_scheduler PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
# The version a job row records (farm/core/version.h), its git description
# written once at configure time.
execute_process(COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                        -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/git_description.cpp
                        -P ${PROJECT_SOURCE_DIR}/cmake/GitDescription.cmake)
target_sources(fuzz_scheduler PRIVATE ${PROJECT_SOURCE_DIR}/farm/core/version.cpp
                                      ${CMAKE_CURRENT_BINARY_DIR}/git_description.cpp)
set_source_files_properties(${PROJECT_SOURCE_DIR}/farm/core/version.cpp PROPERTIES
                            COMPILE_DEFINITIONS VOLFARM_PROJECT_VERSION="${PROJECT_VERSION}")

volfarm_fuzzer(scheduler_messages LIBS fuzz_scheduler
               SEEDS tests/data/fuzz/scheduler_messages)
