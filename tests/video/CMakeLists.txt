volfarm_test(video_tests
  SOURCES video_encoder_test.cpp video_assembly_test.cpp
  LIBS farm_video farm_assembly
  TIMEOUT 120)

# A 2-rank video job through mpirun and farm-render, read back and compared
# frame by frame with a direct render (frame-parallel and data-parallel).
volfarm_test(video_job_mpi_test
  SOURCES video_job_mpi_test.cpp
  LIBS farm
  TIMEOUT 300)
add_dependencies(video_job_mpi_test farm-render)
target_compile_definitions(video_job_mpi_test PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")

# Time steps load once per FrameRenderer while needed, never once per frame.
volfarm_mpi_test(video_frame_cache_mpi NP 1
  SOURCES frame_cache_mpi_test.cpp ${PROJECT_SOURCE_DIR}/tests/worker/mpi_test_main.cpp
  LIBS volfarm_worker TIMEOUT 120)
volfarm_mpi_test(video_frame_cache_mpi NP 2 TARGET video_frame_cache_mpi TIMEOUT 120)
