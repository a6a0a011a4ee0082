# Every tools/bench/bench_*.cc becomes a Google Benchmark binary linking all built modules.
find_package(benchmark REQUIRED)
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cc)
foreach(b ${_benches})
  get_filename_component(n ${b} NAME_WE)
  add_executable(${n} ${b})
  target_link_libraries(${n} PRIVATE ${SFCARVE_ALL_MODULES} benchmark::benchmark sfcarve_warnings)
endforeach()
