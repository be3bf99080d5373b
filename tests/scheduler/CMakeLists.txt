# scheduler/, client/, proto/: the queue, job intake, wire and process
# sessions (plain tests), and the whole front door end to end with real
# processes on loopback (front_door_*).
volfarm_test(scheduler_unit_tests
  SOURCES job_store_test.cpp job_intake_test.cpp wire_test.cpp process_session_test.cpp host_pool_test.cpp
  LIBS volfarm_scheduler TIMEOUT 120)

# End to end: real farm-scheduler, farm-client, mpirun farm-render and
# farm-assemble processes on loopback; every test bounded, every server
# stopped by the test (and by --stop-after).
volfarm_test(front_door_tests SOURCES front_door_test.cpp LIBS farm SQLite::SQLite3 TIMEOUT 300)
add_dependencies(front_door_tests farm-scheduler farm-client farm-render farm-assemble)
target_compile_definitions(front_door_tests PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")
target_include_directories(front_door_tests PRIVATE ${PROJECT_SOURCE_DIR})

volfarm_test(front_door_refusal_tests SOURCES front_door_refusals_test.cpp LIBS volfarm_wire TIMEOUT 180)
add_dependencies(front_door_refusal_tests farm-scheduler farm-client farm-render)
target_include_directories(front_door_refusal_tests PRIVATE ${PROJECT_SOURCE_DIR})

# Accuracy on request through the front door: farm-client estimate, status.
volfarm_test(front_door_accuracy_tests SOURCES front_door_accuracy_test.cpp LIBS nlohmann_json::nlohmann_json TIMEOUT 300)
add_dependencies(front_door_accuracy_tests farm-scheduler farm-client farm-render)
target_include_directories(front_door_accuracy_tests PRIVATE ${PROJECT_SOURCE_DIR})
