find_package(GTest REQUIRED)
include(GoogleTest)
# The main() of every test executable (GoogleTest's, with glog quiet: test_main.cc).
add_library(sfcarve_test_main STATIC test_main.cc)
target_link_libraries(sfcarve_test_main PUBLIC GTest::gtest PRIVATE glog::glog sfcarve_warnings)
# One executable per module test file. A declared test whose file or sfcarve_* dependency is
# missing is a configure error: a test must not disappear silently.
function(sfcarve_test name)
  cmake_parse_arguments(T "HEAVY_LOOPS" "" "DEPS" ${ARGN})
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}_test.cc)
    message(FATAL_ERROR "sfcarve: test ${name}: tests/${name}_test.cc does not exist")
  endif()
  foreach(d ${T_DEPS})
    if(d MATCHES "^sfcarve_" AND NOT TARGET ${d})
      message(FATAL_ERROR "sfcarve: test ${name}: dependency ${d} is not a target")
    endif()
  endforeach()
  add_executable(${name}_test ${name}_test.cc)
  add_dependencies(${name}_test sfcarve)  # tests that run the CLI need it built
  target_link_libraries(${name}_test PRIVATE ${T_DEPS} GTest::gtest sfcarve_test_main
                        sfcarve_warnings)
  # The test code itself at -O1 in a Release build (the library it tests stays at -O3): about a
  # fifth less compile time for the 30-odd test files, which are most of the build. In the
  # sanitizer build (still instrumented) at -O0, the library staying at -O1: an instrumented
  # test file compiles in about 55 % of the time (reliability_test.cc 40 s instead of 70 s:
  # g++ with the flags of build-asan/tests/CMakeFiles/reliability_test.dir/flags.make, -O1
  # replaced by -O0). HEAVY_LOOPS: test files whose own reference computations (brute-force
  # sums, point probes) take most of their run time stay at -O1 there: at -O0 they ran 3-12x
  # longer sanitized (Lattice.ClassificationIsConservative 22 -> 280 s,
  # PrintModel.BoxBandMomentsMatchMidpointRule 13 -> 219 s,
  # Voids.DefaultAdaptivityZeroNeedsNoFallbackAndStaysCompact 20 -> 208 s).
  set(sanitize_opt -O0)
  if(T_HEAVY_LOOPS)
    set(sanitize_opt -O1)
  endif()
  target_compile_options(${name}_test PRIVATE $<$<CONFIG:Release>:-O1>
                         $<$<CONFIG:Sanitize>:${sanitize_opt}>)
  target_compile_definitions(${name}_test PRIVATE
    SFCARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SFCARVE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # Tests that run the CLI find it here.
  gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

sfcarve_test(core      DEPS sfcarve_core sfcarve_geometry sfcarve_lattice)
sfcarve_test(body      DEPS sfcarve_geometry)
sfcarve_test(hydrostatics DEPS sfcarve_geometry)
sfcarve_test(topology  DEPS sfcarve_geometry)
sfcarve_test(mesh_io   DEPS sfcarve_io sfcarve_geometry)
sfcarve_test(threemf   DEPS sfcarve_io ZLIB::ZLIB)
sfcarve_test(vdb_io    DEPS sfcarve_io)
sfcarve_test(base_cut  DEPS sfcarve_geometry)
sfcarve_test(base_cut_search DEPS sfcarve_carve sfcarve_io sfcarve_check)
sfcarve_test(shell     DEPS sfcarve_model sfcarve_io)
sfcarve_test(orient    DEPS sfcarve_model sfcarve_io sfcarve_geometry nlohmann_json::nlohmann_json)
sfcarve_test(repair    DEPS sfcarve_model sfcarve_io sfcarve_geometry TBB::tbb)
sfcarve_test(dirty_models DEPS sfcarve_io sfcarve_geometry nlohmann_json::nlohmann_json)
sfcarve_test(lattice HEAVY_LOOPS DEPS sfcarve_lattice sfcarve_model)
sfcarve_test(integrals HEAVY_LOOPS DEPS sfcarve_lattice)
sfcarve_test(objectives DEPS sfcarve_goals)
sfcarve_test(print_model HEAVY_LOOPS DEPS sfcarve_goals sfcarve_print)
sfcarve_test(print_body DEPS sfcarve_print sfcarve_model sfcarve_geometry)
sfcarve_test(print_carve DEPS sfcarve_carve)
sfcarve_test(solve     DEPS sfcarve_optimize)
sfcarve_test(support HEAVY_LOOPS DEPS sfcarve_lattice)
sfcarve_test(dither    DEPS sfcarve_optimize)
sfcarve_test(refine HEAVY_LOOPS DEPS sfcarve_optimize sfcarve_lattice TBB::tbb)
sfcarve_test(mesh_cleanup HEAVY_LOOPS DEPS sfcarve_geometry)
sfcarve_test(void_sdf  DEPS sfcarve_voids)
sfcarve_test(voids HEAVY_LOOPS DEPS sfcarve_voids sfcarve_geometry sfcarve_optimize)
sfcarve_test(span_raster DEPS sfcarve_check)
sfcarve_test(slicer HEAVY_LOOPS DEPS sfcarve_check)
sfcarve_test(layer_check DEPS sfcarve_check)
sfcarve_test(verify    DEPS sfcarve_check)
sfcarve_test(spin      DEPS sfcarve_goals)
sfcarve_test(float     DEPS sfcarve_goals)
sfcarve_test(float_carve DEPS sfcarve_io sfcarve_geometry)
sfcarve_test(carve     DEPS sfcarve_carve sfcarve_io sfcarve_check)
sfcarve_test(cli       DEPS sfcarve_core sfcarve_cli OpenVDB::openvdb)
sfcarve_test(gcode     DEPS sfcarve_check sfcarve_geometry)
sfcarve_test(section   DEPS sfcarve_check OpenVDB::openvdb)
sfcarve_test(reliability DEPS sfcarve_model sfcarve_io sfcarve_carve sfcarve_check
             OpenVDB::openvdb nlohmann_json::nlohmann_json)
# PrusaSlicer, Cura and Blender (below) run in the Release suite only (scripts/test.sh): not
# built in the sanitizer build.
if(NOT SFCARVE_SANITIZE)
  sfcarve_test(prusa_slicer DEPS sfcarve_check sfcarve_io sfcarve_geometry)
  sfcarve_test(cura_slicer DEPS nlohmann_json::nlohmann_json)
endif()

# Costs of the longest tests, so a fresh build directory runs them first (test_costs.cmake).
# Appended after every gtest_discover_tests include file, so it sees the discovered tests.
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/test_costs.cmake)

# Blender (tools/blender/sfcarve_inspect.py) on a coarse tower carve; the assertions run inside
# Blender (tests/blender/check_inspect.py). Fails, not skips, when blender is missing.
if(TARGET sfcarve_io AND NOT SFCARVE_SANITIZE)
  add_executable(grid_facts blender/grid_facts.cc)
  target_link_libraries(grid_facts PRIVATE OpenVDB::openvdb Eigen3::Eigen nlohmann_json::nlohmann_json sfcarve_warnings)
  add_test(NAME Blender.inspect
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender/blender_test.sh $<TARGET_FILE:sfcarve>
                   $<TARGET_FILE:grid_facts> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/blender_work)
  set_tests_properties(Blender.inspect PROPERTIES TIMEOUT 900 COST 7)  # COST: test_costs.cmake
endif()

# The library's includes name their folder and run from later folders to earlier ones only
# (src/CMakeLists.txt, cmake/check_layers.cmake).
add_test(NAME Layout.IncludesRunDownward
         COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}/src "-DFOLDERS=${SFCARVE_FOLDERS}"
                 -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
