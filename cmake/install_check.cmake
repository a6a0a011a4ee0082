# ctest Install.Help: `cmake --install BUILD --prefix PREFIX` into a fresh prefix, then runs
# PREFIX/bin/sfcarve --help and --version. Usage:
#   cmake -DBUILD=<build dir> -DPREFIX=<empty dir> -DVERSION=<x.y.z> -P install_check.cmake
file(REMOVE_RECURSE "${PREFIX}")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD}" --prefix "${PREFIX}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}):\n${out}${err}")
endif()
set(exe "${PREFIX}/bin/sfcarve")
if(NOT EXISTS "${exe}")
  message(FATAL_ERROR "${exe} was not installed:\n${out}")
endif()
execute_process(COMMAND "${exe}" --help RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "usage: sfcarve COMMAND" OR NOT out MATCHES "exit codes:")
  message(FATAL_ERROR "${exe} --help: exit ${rc}\n${out}${err}")
endif()
execute_process(COMMAND "${exe}" --version RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out STREQUAL "sfcarve ${VERSION}\n")
  message(FATAL_ERROR "${exe} --version: exit ${rc}, printed '${out}', expected 'sfcarve ${VERSION}'")
endif()
message(STATUS "installed and ran ${exe}")
