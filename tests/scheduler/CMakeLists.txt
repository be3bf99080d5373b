# scheduler/, client/, proto/: the queue, job intake, wire and process
# sessions (plain tests), and the whole front door end to end with real
# processes on loopback (front_door_*).
volfarm_test(scheduler_unit_tests
  SOURCES job_store_test.cpp job_intake_test.cpp wire_test.cpp process_session_test.cpp host_pool_test.cpp
    segment_form_test.cpp
  LIBS volfarm_scheduler TIMEOUT 120)

# The live preview's parts: the shrunk frame, the throttle, the scheduler's store, farm-client's file.
volfarm_test(live_preview_unit_tests SOURCES live_preview_unit_test.cpp
  LIBS volfarm_worker volfarm_scheduler volfarm_client TIMEOUT 60)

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

# Warm sessions: farm-render --serve under the real session launcher against
# cold launches of the same commands.
volfarm_test(warm_session_tests SOURCES warm_session_test.cpp LIBS volfarm_scheduler farm TIMEOUT 300)
add_dependencies(warm_session_tests farm-render)
target_compile_definitions(warm_session_tests PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")
target_include_directories(warm_session_tests PRIVATE ${PROJECT_SOURCE_DIR})

# Warm sessions through the front door, and its faults.
volfarm_test(session_front_door_tests SOURCES session_front_door_test.cpp LIBS farm SQLite::SQLite3 TIMEOUT 300)
add_dependencies(session_front_door_tests farm-scheduler farm-client farm-render farm-assemble)
target_compile_definitions(session_front_door_tests PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")
target_include_directories(session_front_door_tests PRIVATE ${PROJECT_SOURCE_DIR})

# The front door's output tests once more with warm sessions (the others run
# the cold path, one launch per task, as the harness gives --no-sessions).
add_test(NAME front_door_tests_in_sessions
  COMMAND front_door_tests
    --gtest_filter=FrontDoor.AChunkedVideoIsTheSingleRunsVideo:FrontDoor.ASamplesJobIsTheSingleRunsFolder:FrontDoor.TwoClientsAtOnce:FrontDoor.AJobThatAlwaysFailsEndsWithTheReason)
set_tests_properties(front_door_tests_in_sessions PROPERTIES TIMEOUT 300 ENVIRONMENT "VOLFARM_TEST_SESSIONS=1")

# Accuracy on request through the front door: farm-client estimate, status.
volfarm_test(front_door_accuracy_tests SOURCES front_door_accuracy_test.cpp LIBS nlohmann_json::nlohmann_json TIMEOUT 300)
add_dependencies(front_door_accuracy_tests farm-scheduler farm-client farm-render)
target_include_directories(front_door_accuracy_tests PRIVATE ${PROJECT_SOURCE_DIR})

# The memory budget of warm sessions: its arithmetic (the real sessions: WarmSession.AMemoryBudget*).
volfarm_test(session_budget_tests SOURCES session_budget_test.cpp LIBS volfarm_scheduler TIMEOUT 30)
target_include_directories(session_budget_tests PRIVATE ${PROJECT_SOURCE_DIR})

# The live preview end to end: farm-render's rank 0 -> farm-scheduler -> farm-client watch --preview.
volfarm_test(live_preview_tests SOURCES live_preview_test.cpp LIBS farm TIMEOUT 240)
add_dependencies(live_preview_tests farm-scheduler farm-client farm-render)
target_compile_definitions(live_preview_tests PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")
target_include_directories(live_preview_tests PRIVATE ${PROJECT_SOURCE_DIR})

# The soak's short form: 8 clients, 60 jobs, sessions killed at random (bench/bench_soak: the long one).
volfarm_test(soak_tests SOURCES soak_test.cpp LIBS farm volfarm_wire SQLite::SQLite3 TIMEOUT 300)
add_dependencies(soak_tests farm-scheduler farm-client farm-render farm-assemble)
target_compile_definitions(soak_tests PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")
target_include_directories(soak_tests PRIVATE ${PROJECT_SOURCE_DIR})
