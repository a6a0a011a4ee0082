# The CLI: one file per subcommand. The error boundary (cli_run.cc), the signal handling and the
# glog set-up are a library of their own so tests/cli_test.cc can link them.
add_library(sfcarve_cli STATIC cli_run.cc cli_signals.cc cli_logging.cc)
target_include_directories(sfcarve_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sfcarve_cli PUBLIC sfcarve_core PRIVATE glog::glog sfcarve_warnings)

add_executable(sfcarve main.cc cmd_voxelize.cc cmd_carve.cc goal_options.cc cmd_verify.cc cmd_section.cc)
target_link_libraries(sfcarve PRIVATE sfcarve_cli sfcarve_model sfcarve_io sfcarve_carve
                      sfcarve_check Boost::program_options TBB::tbb sfcarve_warnings)
# The sanitizer build compiles the CLI's own code at -O0 (still instrumented; the library stays
# at -O1): the subcommand files are thin layers, and compile in about half the time.
target_compile_options(sfcarve PRIVATE $<$<CONFIG:Sanitize>:-O0>)
install(TARGETS sfcarve RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
