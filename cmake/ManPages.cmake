# A man page per program, generated at build time from its --help and
# --version by help2man (cmake/ManPage.cmake), into BUILD/man/man1/, installed
# into share/man/man1/. Off with -DVOLFARM_MAN_PAGES=OFF (help2man missing).
option(VOLFARM_MAN_PAGES "generate and install man pages with help2man" ON)
if(NOT VOLFARM_MAN_PAGES)
  return()
endif()
find_program(HELP2MAN help2man REQUIRED)  # Debian: help2man (deploy/install-deps.sh)

set(VOLFARM_MAN_SUMMARY_farm-render "render an image, video or sample-image job on MPI ranks")
set(VOLFARM_MAN_SUMMARY_farm-scheduler "the volfarm job server: a durable queue that runs jobs on MPI ranks")
set(VOLFARM_MAN_SUMMARY_farm-client "submit volfarm jobs, watch and fetch them, explore sample sets")
set(VOLFARM_MAN_SUMMARY_farm-convert "convert raw, NRRD and NIfTI-1 volumes to OpenVDB")
set(VOLFARM_MAN_SUMMARY_farm-recolor "recolour one view of a volfarm sample-image set")
set(VOLFARM_MAN_SUMMARY_farm-assemble "join a volfarm job's task outputs into one video or sample set")

set(man_pages)
foreach(program ${VOLFARM_PROGRAMS})
  set(page ${PROJECT_BINARY_DIR}/man/man1/${program}.1.gz)
  add_custom_command(OUTPUT ${page}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/man/man1
    # farm-render starts MPI even for --help; Open MPI refuses root unless told.
    COMMAND ${CMAKE_COMMAND} -E env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
            ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:${program}> -DNAME=${program}
            "-DSUMMARY=${VOLFARM_MAN_SUMMARY_${program}}" -DBUILD_DIR=${PROJECT_BINARY_DIR} -DOUTPUT=${page} -P ${PROJECT_SOURCE_DIR}/cmake/ManPage.cmake
    DEPENDS ${program} ${PROJECT_SOURCE_DIR}/cmake/ManPage.cmake
    COMMENT "man page of ${program}" VERBATIM)
  list(APPEND man_pages ${page})
endforeach()
add_custom_target(volfarm_man_pages ALL DEPENDS ${man_pages})
install(FILES ${man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
