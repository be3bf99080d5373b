# cmake -DPROGRAM=path -DNAME=farm-client -DSUMMARY=... -DBUILD_DIR=... -DOUTPUT=farm-client.1.gz -P ManPage.cmake
# One man page from the program's own --help and --version (help2man), with a
# COMMANDS section holding each subcommand's --help (the subcommands are read
# from the "Subcommands:" list of --help) and a SEE ALSO pointing at the
# installed documentation; gzip -9n, as Debian installs man pages.
execute_process(COMMAND ${PROGRAM} --help OUTPUT_VARIABLE help RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${PROGRAM} --help exited ${rc}")
endif()

# roff-safe preformatted text: backslashes escaped, a leading dot or quote neutralised.
function(roff_preformatted text out)
  string(REPLACE "\\" "\\e" text "${text}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" text "${text}")
  set(${out} ".nf\n${text}\n.fi\n" PARENT_SCOPE)
endfunction()

string(CONCAT include "[SEE ALSO]\nThe documentation installed with volfarm, in share/doc/volfarm/ under its "
       "prefix (/usr/share/doc/volfarm/ for the Debian package): README.md, docs/job-format.md and docs/job.xsd "
       "(the job XML), docs/scheduler.md (the farm), docs/explorer.md, and examples/.\n")
string(FIND "${help}" "\nSubcommands:\n" at)
if(at GREATER -1)
  string(SUBSTRING "${help}" ${at} -1 list)
  string(REGEX MATCHALL "\n  [a-z][a-z0-9-]*" subcommands "${list}")
  string(APPEND include "[COMMANDS]\n")
  foreach(sub ${subcommands})
    string(STRIP "${sub}" sub)
    execute_process(COMMAND ${PROGRAM} ${sub} --help OUTPUT_VARIABLE subhelp RESULT_VARIABLE rc)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "${PROGRAM} ${sub} --help exited ${rc}")
    endif()
    string(REPLACE "${PROGRAM}" "${NAME}" subhelp "${subhelp}")  # CLI11's usage line names argv[0]
    string(REPLACE "${BUILD_DIR}/" "PREFIX/" subhelp "${subhelp}")  # a default in the build tree
    roff_preformatted("${subhelp}" text)
    string(APPEND include ".SS ${NAME} ${sub}\n${text}")
  endforeach()
endif()
get_filename_component(dir ${OUTPUT} DIRECTORY)
file(WRITE ${dir}/${NAME}.h2m "${include}")
execute_process(COMMAND help2man --no-info --section 1 --name "${SUMMARY}" --include ${dir}/${NAME}.h2m
                        --output ${dir}/${NAME}.1 ${PROGRAM} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "help2man ${PROGRAM} failed")
endif()
# A default shown in --help that lies in the build tree (farm-client's --page) is
# PREFIX/... once installed; help2man may have escaped its dashes.
file(READ ${dir}/${NAME}.1 page)
string(REPLACE "-" "\\-" escaped_build_dir "${BUILD_DIR}")
string(REPLACE "${BUILD_DIR}/" "PREFIX/" page "${page}")
string(REPLACE "${escaped_build_dir}/" "PREFIX/" page "${page}")
file(WRITE ${dir}/${NAME}.1 "${page}")
execute_process(COMMAND gzip -9nf ${dir}/${NAME}.1 RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "gzip ${dir}/${NAME}.1 failed")
endif()
