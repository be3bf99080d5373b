volfarm_test(io_importers_test SOURCES importers_test.cpp importer_limits_test.cpp LIBS farm_io)
# Files cut short, foreign and corrupt, every format: one short line, at once.
volfarm_test(io_truncated_files_test SOURCES truncated_files_test.cpp LIBS farm_io)
volfarm_test(io_vdb_file_test SOURCES vdb_file_test.cpp LIBS farm_io)
# The one test TU with OpenVDB: it makes VDB files farm-convert would not write.
volfarm_test(io_vdb_foreign_test SOURCES vdb_foreign_test.cpp LIBS farm_io)
add_dependencies(io_vdb_foreign_test farm-render)
target_compile_definitions(io_vdb_foreign_test PRIVATE MPIEXEC="${MPIEXEC_EXECUTABLE}")
volfarm_test(io_time_series_test SOURCES time_series_test.cpp LIBS farm_io)
volfarm_test(io_farm_convert_test SOURCES farm_convert_test.cpp LIBS farm_io TIMEOUT 120)
add_dependencies(io_farm_convert_test farm-convert)
# Thresholded scans, binary masks: empty space rendered empty and skipped.
volfarm_test(io_empty_space_render_test SOURCES empty_space_render_test.cpp LIBS farm_io)
