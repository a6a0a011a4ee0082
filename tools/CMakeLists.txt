add_subdirectory(sfcarve)
add_subdirectory(fuzz)
if(NOT SFCARVE_SANITIZE)
  add_subdirectory(samples)  # the sample generator needs no sanitizer run
endif()
if(SFCARVE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
