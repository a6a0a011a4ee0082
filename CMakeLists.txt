cmake_minimum_required(VERSION 3.18)
project(sfcarve VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
include(GNUInstallDirs)

# The version (project() above) reaches the code through one generated header.
set(SFCARVE_GENERATED_DIR ${PROJECT_BINARY_DIR}/generated)
configure_file(cmake/version.h.in ${SFCARVE_GENERATED_DIR}/sfcarve/core/version.h @ONLY)

option(SFCARVE_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SFCARVE_BUILD_TESTS "Build GoogleTest tests" ON)
option(SFCARVE_BUILD_BENCH "Build Google Benchmark micro-benchmarks" ON)

# Order matters on Debian 12: Ceres, then TBB, then OpenVDB. Debian ships FindOpenVDB.cmake in
# its multiarch library directory (e.g. /usr/lib/x86_64-linux-gnu/cmake/OpenVDB).
if(CMAKE_LIBRARY_ARCHITECTURE)
  list(APPEND CMAKE_MODULE_PATH /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB)
endif()
find_package(Ceres REQUIRED)
find_package(glog REQUIRED)  # the mains set glog's flags (cli_logging.cc, tests/test_main.cc)
find_package(TBB REQUIRED)
find_package(OpenVDB REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Boost REQUIRED COMPONENTS program_options)
find_package(assimp REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json REQUIRED)

# Warnings for our own targets (they link sfcarve_warnings). Warnings become errors with
# -DCMAKE_COMPILE_WARNING_AS_ERROR=ON (CMake >= 3.24), which scripts/setup.sh passes; a build by
# hand (e.g. with another compiler) keeps them warnings.
add_library(sfcarve_warnings INTERFACE)
target_compile_options(sfcarve_warnings INTERFACE -Wall -Wextra)
if(CMAKE_COMPILE_WARNING_AS_ERROR AND CMAKE_VERSION VERSION_LESS 3.24)
  target_compile_options(sfcarve_warnings INTERFACE -Werror)  # older CMake ignores the variable
endif()

# The sanitizer build: -O1 without debug info keeps OpenVDB-heavy translation units quick to
# compile and the tests quick enough to run (scripts/test.sh uses CMAKE_BUILD_TYPE=Sanitize).
set(CMAKE_CXX_FLAGS_SANITIZE "-O1 -g0" CACHE STRING "" FORCE)
# Use OpenVDB's own instantiations of meshToVolume and VolumeToMesh (libopenvdb.so, built with
# OPENVDB_USE_EXPLICIT_INSTANTIATION) instead of compiling them in shell.cc and void_sdf.cc:
# about 100 s less CPU per build, but the library's copies (Debian: -O2) mesh voids about 15 %
# slower. On in the sanitizer build, whose build time matters more than its speed.
option(SFCARVE_OPENVDB_LIBRARY_INSTANCES "Use libopenvdb's template instances (faster build)"
       ${SFCARVE_SANITIZE})
if(SFCARVE_OPENVDB_LIBRARY_INSTANCES)
  add_compile_definitions(SFCARVE_OPENVDB_LIBRARY_INSTANCES)
endif()
if(SFCARVE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Before tools/: tools/fuzz registers its bounded fuzz runs as tests.
if(SFCARVE_BUILD_TESTS)
  enable_testing()
endif()
add_subdirectory(src)
add_subdirectory(tools)
if(SFCARVE_BUILD_TESTS)
  add_subdirectory(tests)
  # The install rules give a working PREFIX/bin/sfcarve.
  add_test(NAME Install.Help
           COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
                   -DPREFIX=${PROJECT_BINARY_DIR}/install-check -DVERSION=${PROJECT_VERSION}
                   -P ${PROJECT_SOURCE_DIR}/cmake/install_check.cmake)
endif()
