# The generator of vdb_samples/ (docs/samples.md). Built when its source exists.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/gen_samples.cc AND TARGET sfcarve_io)
  add_executable(gen_samples gen_samples.cc float_samples.cc)
  target_link_libraries(gen_samples PRIVATE sfcarve_io sfcarve_geometry sfcarve_goals OpenVDB::openvdb sfcarve_warnings)
endif()
