# What `cmake --install BUILD --prefix P` puts under P (and the Debian
# package under /usr), in one place:
#   bin/                         the six programs
#   share/volfarm/explorer/      the explorer page (farm-client finds it relative to itself)
#   share/volfarm/slurm/         the Slurm batch scripts
#   share/volfarm/modulefiles/   an environment-modules / Lmod modulefile naming this prefix
#   share/doc/volfarm/           README.md, docs/ (job-format.md, job.xsd, ...) and examples/
#                                (the jobs, and scheduler.toml: the service's example config)
#   share/man/man1/              a man page per program (cmake/ManPages.cmake)
#   lib/systemd/system/          farm-scheduler.service (installed, not enabled)
# Nothing installed refers to the build or source tree: programs find each
# other and the page relative to themselves, and the files that name a
# program's path are written at install time with the prefix of that install
# (tests/install/ checks it).

set(VOLFARM_PROGRAMS farm-render farm-scheduler farm-client farm-convert farm-recolor farm-assemble)
install(TARGETS ${VOLFARM_PROGRAMS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
include(${CMAKE_CURRENT_LIST_DIR}/ManPages.cmake)

install(DIRECTORY client/explorer/ DESTINATION ${CMAKE_INSTALL_DATADIR}/volfarm/explorer)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
install(FILES deploy/systemd/scheduler.toml DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)

# volfarm_install_rewritten(SOURCE DESTINATION [PROGRAM] REPLACE text replacement ...)
# Installs SOURCE into DESTINATION with each text replaced; "@PREFIX@" in a
# replacement is the prefix of the install being made (cmake --install
# --prefix, or the package's /usr), known only at install time.
function(volfarm_install_rewritten source destination)
  cmake_parse_arguments(ARG "PROGRAM" "" "REPLACE" ${ARGN})
  get_filename_component(name ${source} NAME)
  set(staged ${PROJECT_BINARY_DIR}/install-staging/${name})
  set(permissions OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
  if(ARG_PROGRAM)
    list(APPEND permissions OWNER_EXECUTE GROUP_EXECUTE WORLD_EXECUTE)
  endif()
  set(code "file(READ [[${PROJECT_SOURCE_DIR}/${source}]] text)\n")
  while(ARG_REPLACE)
    list(POP_FRONT ARG_REPLACE from to)
    string(APPEND code "string(REPLACE [[@PREFIX@]] \"\${CMAKE_INSTALL_PREFIX}\" to [[${to}]])\n"
                       "string(FIND \"\${text}\" [[${from}]] at)\n"
                       "if(at EQUAL -1)\n  message(FATAL_ERROR [[${source} no longer holds '${from}': update cmake/Install.cmake]])\nendif()\n"
                       "string(REPLACE [[${from}]] \"\${to}\" text \"\${text}\")\n")
  endwhile()
  string(APPEND code "file(WRITE [[${staged}]] \"\${text}\")\n"
                     "file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${destination}\" TYPE FILE\n"
                     "     PERMISSIONS ${permissions} FILES [[${staged}]])\n")
  install(CODE "${code}")
endfunction()

# The service runs the installed farm-scheduler; its Documentation is the installed page.
volfarm_install_rewritten(deploy/systemd/farm-scheduler.service lib/systemd/system
  REPLACE /usr/local/bin/farm-scheduler @PREFIX@/${CMAKE_INSTALL_BINDIR}/farm-scheduler
          file:///usr/share/doc/volfarm/scheduler.md file://@PREFIX@/${CMAKE_INSTALL_DOCDIR}/docs/scheduler.md)
# The batch scripts fall back on the installed farm-render, not a build tree's.
volfarm_install_rewritten(deploy/slurm/render.sbatch ${CMAKE_INSTALL_DATADIR}/volfarm/slurm PROGRAM
  REPLACE "echo build/release/worker/farm-render" "echo @PREFIX@/${CMAKE_INSTALL_BINDIR}/farm-render"
          "else build/release/worker/\n# of that folder." "else @PREFIX@/${CMAKE_INSTALL_BINDIR}/farm-render\n# (this installation's).")
volfarm_install_rewritten(deploy/slurm/render-array.sbatch ${CMAKE_INSTALL_DATADIR}/volfarm/slurm PROGRAM
  REPLACE "echo build/release/worker/farm-render" "echo @PREFIX@/${CMAKE_INSTALL_BINDIR}/farm-render")
# A modulefile for HPC sites that install under their own prefix.
volfarm_install_rewritten(deploy/modules/volfarm ${CMAKE_INSTALL_DATADIR}/volfarm/modulefiles
  REPLACE "set prefix @PREFIX@" "set prefix @PREFIX@"
          "Documentation: @PREFIX@/" "Documentation: @PREFIX@/")
