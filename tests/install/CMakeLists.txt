# The installed tree on its own: cmake --install into a temporary prefix, then
# the tools from there with the source and build trees hidden (install_test.sh).
# The Debian package is tested after ctest by deploy/package-test.sh, since it
# installs system-wide.
add_test(NAME install.prefix
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install.prefix PROPERTIES TIMEOUT 900)

# Every program prints its version, GNU style (help2man reads the first line):
# "farm-render (volfarm) 0.1.0 (git DESCRIPTION)", the git part only from a checkout.
foreach(program farm-render farm-scheduler farm-client farm-convert farm-recolor farm-assemble)
  add_test(NAME version.${program} COMMAND ${program} --version)
  string(REPLACE "." "\\." version_pattern ${PROJECT_VERSION})
  set_tests_properties(version.${program} PROPERTIES TIMEOUT 60
    PASS_REGULAR_EXPRESSION "^${program} \\(volfarm\\) ${version_pattern}( \\(git [^)]+\\))?\n$"
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
endforeach()
