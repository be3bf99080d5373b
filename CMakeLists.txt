cmake_minimum_required(VERSION 3.25)
project(volfarm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(VOLFARM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(VOLFARM_BUILD_BENCH "Build the benchmarks under bench/" ON)
option(VOLFARM_FUZZ "Build only the libFuzzer targets of fuzz/ (clang; the fuzz preset)" OFF)

if(VOLFARM_FUZZ)
  enable_testing()
  add_subdirectory(fuzz)
  return()
endif()

include(GNUInstallDirs)
include(cmake/Dependencies.cmake)

# Warnings for our own code only (third-party headers are included as SYSTEM).
set(VOLFARM_WARNINGS -Wall -Wextra)

add_subdirectory(farm)
add_subdirectory(proto)
add_subdirectory(worker)
add_subdirectory(tools)
add_subdirectory(scheduler)
add_subdirectory(client)
if(VOLFARM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(VOLFARM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# What `cmake --install` and the Debian package (cpack -G DEB) hold.
include(cmake/Install.cmake)
include(cmake/Package.cmake)
