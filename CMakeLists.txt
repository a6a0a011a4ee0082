cmake_minimum_required(VERSION 3.18)
project(sfcarve VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(SFCARVE_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SFCARVE_BUILD_TESTS "Build GoogleTest tests" ON)
option(SFCARVE_BUILD_BENCH "Build Google Benchmark micro-benchmarks" ON)

# Order matters on Debian 12 (docs/build.md): Ceres, then TBB, then OpenVDB.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(Ceres REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenVDB REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Boost REQUIRED COMPONENTS program_options)
find_package(assimp REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json REQUIRED)

# Warnings as errors for our own code only (set per target in sfcarve_warnings).
add_library(sfcarve_warnings INTERFACE)
target_compile_options(sfcarve_warnings INTERFACE -Wall -Wextra -Werror)

# The sanitizer build: -O1 without debug info keeps OpenVDB-heavy translation units quick to
# compile and the tests quick enough to run (scripts/test.sh uses CMAKE_BUILD_TYPE=Sanitize).
set(CMAKE_CXX_FLAGS_SANITIZE "-O1 -g0" CACHE STRING "" FORCE)
if(SFCARVE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(src)
add_subdirectory(tools)
if(SFCARVE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
