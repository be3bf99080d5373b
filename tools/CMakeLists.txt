# Command-line tools of farm/ (no MPI): one folder per tool would be overkill,
# so one source file per tool.
foreach(tool farm-convert farm-recolor farm-assemble)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}.cpp)
    add_executable(${tool} ${tool}.cpp)
    target_compile_options(${tool} PRIVATE ${VOLFARM_WARNINGS})
    target_link_libraries(${tool} PRIVATE farm CLI11::CLI11)
  endif()
endforeach()
