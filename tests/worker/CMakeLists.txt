# worker/: decomposition, compositing schedules and wire format (plain tests),
# compositing and render groups under mpirun, and rank-failure handling.
volfarm_test(worker_decomposition_test SOURCES decomposition_test.cpp LIBS volfarm_worker)
volfarm_test(worker_compositing_plan_test SOURCES half_float_test.cpp composite_plan_test.cpp LIBS volfarm_worker)
volfarm_test(worker_memory_estimate_test SOURCES memory_estimate_test.cpp LIBS volfarm_worker)
volfarm_test(worker_pilot_memory_test SOURCES pilot_memory_test.cpp LIBS volfarm_worker)

volfarm_mpi_test(worker_compositing_mpi NP 1 SOURCES compositing_mpi_test.cpp mpi_test_main.cpp
                 LIBS volfarm_worker TIMEOUT 120)
foreach(np 2 3 4)
  volfarm_mpi_test(worker_compositing_mpi NP ${np} TARGET worker_compositing_mpi TIMEOUT 120)
endforeach()

# The memory model against the peaks a FrameRenderer reaches, on one rank and two.
volfarm_mpi_test(worker_memory_model_mpi NP 1 SOURCES memory_model_mpi_test.cpp mpi_test_main.cpp
                 LIBS volfarm_worker TIMEOUT 180)
volfarm_mpi_test(worker_memory_model_mpi NP 2 TARGET worker_memory_model_mpi TIMEOUT 180)

# Render groups: the frame queue, and finished video frames mailed to world rank 0.
volfarm_mpi_test(worker_render_groups_mpi NP 1 SOURCES render_groups_mpi_test.cpp frame_mail_mpi_test.cpp mpi_test_main.cpp
                 LIBS volfarm_worker TIMEOUT 120)
foreach(np 2 3 4)
  volfarm_mpi_test(worker_render_groups_mpi NP ${np} TARGET worker_render_groups_mpi TIMEOUT 120)
endforeach()

# The failure test runs mpirun itself on a small job in which one rank fails.
add_executable(worker_failing_rank failing_rank_main.cpp)
target_compile_options(worker_failing_rank PRIVATE ${VOLFARM_WARNINGS})
target_link_libraries(worker_failing_rank PRIVATE volfarm_worker)
volfarm_test(worker_failure_test SOURCES failure_test.cpp TIMEOUT 120)
add_dependencies(worker_failure_test worker_failing_rank)
target_compile_definitions(worker_failure_test PRIVATE
  FAILING_RANK_EXE="$<TARGET_FILE:worker_failing_rank>" MPIEXEC="${MPIEXEC_EXECUTABLE}")

# End to end: FrameRenderer on P ranks against the same renderer on one rank.
volfarm_mpi_test(worker_distributed_render_mpi NP 1 SOURCES distributed_render_mpi_test.cpp mpi_test_main.cpp
                 LIBS volfarm_worker TIMEOUT 300)
foreach(np 2 3 4)
  volfarm_mpi_test(worker_distributed_render_mpi NP ${np} TARGET worker_distributed_render_mpi TIMEOUT 300)
endforeach()
# Five ranks (an odd k-d split) for the scene effects.
volfarm_mpi_test(worker_distributed_render_mpi NP 5 TARGET worker_distributed_render_mpi TIMEOUT 300
                 ARGS --gtest_filter=*SceneEffects*)

# End to end: mpirun -np 3 farm-render on a video job; one rank is SIGKILLed,
# or fails by an exception (a time step's file deleted mid-job).
volfarm_test(worker_farm_render_kill_test SOURCES farm_render_kill_test.cpp TIMEOUT 120)
add_dependencies(worker_farm_render_kill_test farm-render farm-convert)
target_compile_definitions(worker_farm_render_kill_test PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")

# Errors before work: the real farm-render refuses user errors before rendering,
# with one line and exit code 2, alone and under mpirun -np 2.
volfarm_test(worker_farm_render_errors_test SOURCES farm_render_errors_test.cpp TIMEOUT 300)
add_dependencies(worker_farm_render_errors_test farm-render farm-convert)
target_compile_definitions(worker_farm_render_errors_test PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")

# farm-render's task options (--frames, --segment, --timesteps, --data-root)
# and farm-assemble, as farm-scheduler runs them.
volfarm_test(worker_farm_render_task_test SOURCES farm_render_task_test.cpp LIBS farm TIMEOUT 180)
add_dependencies(worker_farm_render_task_test farm-render farm-assemble)
target_include_directories(worker_farm_render_task_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(worker_farm_render_task_test PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")

# A frame in stripes over ranks that each hold the whole volume (a task's first
# frame in groups of one rank) against one rank's whole render, bit for bit.
volfarm_mpi_test(worker_frame_stripes_mpi NP 1 SOURCES frame_stripes_mpi_test.cpp mpi_test_main.cpp
                 LIBS volfarm_worker TIMEOUT 120)
foreach(np 2 3)
  volfarm_mpi_test(worker_frame_stripes_mpi NP ${np} TARGET worker_frame_stripes_mpi TIMEOUT 120)
endforeach()
