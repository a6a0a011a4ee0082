# The library: one folder per stage or concern under sfcarve/, one static library per folder
# (sfcarve_<folder>), declared in that folder's CMakeLists.txt. The folders in the order of
# SFCARVE_FOLDERS below form layers: a folder includes only headers of its own and of earlier
# folders (checked by the test Layout.IncludesRunDownward, cmake/check_layers.cmake). A listed
# source that does not exist is a configure error (not a silently smaller build).
set(SFCARVE_FOLDERS core geometry lattice print io model goals optimize voids check carve
    CACHE INTERNAL "")
set(SFCARVE_ALL_MODULES "" CACHE INTERNAL "")
function(sfcarve_module)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  get_filename_component(name ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  foreach(s ${M_SOURCES})
    if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${s})
      message(FATAL_ERROR "sfcarve: module ${name}: source ${s} does not exist")
    endif()
  endforeach()
  add_library(sfcarve_${name} STATIC ${M_SOURCES})
  # src/ for "sfcarve/<folder>/x.h"; the generated dir for "sfcarve/core/version.h".
  target_include_directories(sfcarve_${name} PUBLIC ${SFCARVE_SOURCE_ROOT} ${SFCARVE_GENERATED_DIR})
  target_link_libraries(sfcarve_${name} PUBLIC ${M_DEPS} PRIVATE sfcarve_warnings)
  set(SFCARVE_ALL_MODULES ${SFCARVE_ALL_MODULES} sfcarve_${name} CACHE INTERNAL "")
endfunction()

set(SFCARVE_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
foreach(folder ${SFCARVE_FOLDERS})
  add_subdirectory(sfcarve/${folder})
endforeach()
