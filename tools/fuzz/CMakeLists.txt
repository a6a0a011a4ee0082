# The reader fuzzer (fuzz_readers.cc): built with the project, a bounded run is a ctest (also in
# the sanitizer build, scripts/test.sh). Longer runs: see the comment at the top of the file.
add_executable(fuzz_readers fuzz_readers.cc)
target_link_libraries(fuzz_readers PRIVATE sfcarve_io OpenVDB::openvdb sfcarve_warnings)
# The driver at -O0 in the sanitizer build (the readers it drives stay at -O1): faster to compile.
target_compile_options(fuzz_readers PRIVATE $<$<CONFIG:Sanitize>:-O0>)
target_compile_definitions(fuzz_readers PRIVATE SFCARVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Mutated inputs per mesh format in the bounded ctest run (scripts/test.sh sets fewer, to stay
# within the test command's time budget; a longer run is `fuzz_readers --iterations N`).
set(SFCARVE_FUZZ_ITERATIONS 2000 CACHE STRING "Mutated inputs per format in ctest FuzzReaders.Bounded")
if(SFCARVE_BUILD_TESTS)
  add_test(NAME FuzzReaders.Bounded COMMAND fuzz_readers --iterations ${SFCARVE_FUZZ_ITERATIONS} --seed 1
           --formats obj,stl,ply,off,3mf)
  set_tests_properties(FuzzReaders.Bounded PROPERTIES TIMEOUT 900 COST 48)  # COST: tests/test_costs.cmake
  # .vdb inputs are probed in a child process each (isolate.h); some corrupt ones keep OpenVDB
  # busy until the probe's timeout, so the bounded run is short.
  add_test(NAME FuzzReaders.Vdb COMMAND fuzz_readers --iterations 20 --seed 1 --formats vdb)
  set_tests_properties(FuzzReaders.Vdb PROPERTIES TIMEOUT 900 COST 79)
endif()
