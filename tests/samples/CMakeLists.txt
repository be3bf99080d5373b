# farm/samples/ and the samples job: layout, packing, manifest, depth layers
# and recolouring (plain tests, no MPI), farm-recolor end to end, and a small
# samples job on 2 ranks.
volfarm_test(samples_unit_tests
  SOURCES sample_layout_test.cpp strip_packing_test.cpp manifest_test.cpp depth_layers_test.cpp recolor_test.cpp
  LIBS farm_samples)

# Recolour of JPEG opacity maps against a direct render; JPEG quality vs size.
volfarm_test(samples_recolor_tests SOURCES recolor_render_test.cpp LIBS farm_samples TIMEOUT 300)

volfarm_test(samples_recolor_cli_tests SOURCES farm_recolor_cli_test.cpp LIBS farm_samples TIMEOUT 120)
add_dependencies(samples_recolor_cli_tests farm-recolor farm-render)

volfarm_mpi_test(samples_job_mpi NP 2 SOURCES samples_job_mpi_test.cpp ../worker/mpi_test_main.cpp
                 LIBS volfarm_worker TIMEOUT 180)
