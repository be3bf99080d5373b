# Accuracy on request (docs/accuracy.md): the estimate in one process, and
# the contract of farm-render with a target (statistics line, manifest and
# video fields, --estimate --json, the refusal of an unreachable target).
volfarm_test(accuracy_tests SOURCES accuracy_test.cpp LIBS farm_accuracy farm_core TIMEOUT 300)
volfarm_test(accuracy_cli_tests SOURCES accuracy_cli_test.cpp LIBS farm TIMEOUT 600)
add_dependencies(accuracy_cli_tests farm-render farm-assemble)
