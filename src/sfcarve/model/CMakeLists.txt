# The model to carve: read, repair, cut, estimate, shell level set and lattice classification.
sfcarve_module(SOURCES shell.cc prepare.cc estimate.cc repair.cc repair_cgal.cc orient.cc hull_cgal.cc
               DEPS sfcarve_io sfcarve_geometry sfcarve_lattice OpenVDB::openvdb TBB::tbb)
# CGAL (header only, Debian libcgal-dev) is compiled in repair_cgal.cc and hull_cgal.cc alone:
# its exact number types come from GMP and MPFR, and its interval arithmetic needs
# -frounding-math, which the other files of the module do not get (their floating-point code
# stays as it was). GCC 12 warns "may be used uninitialized" inside CGAL's and Boost's
# boost::optional code once the sanitizers instrument it (a known false positive of
# -Wmaybe-uninitialized): off for these files only.
# In the sanitizer build these two files are compiled without the sanitizers
# (-fno-sanitize=all; the rest of the module, repair.cc and orient.cc included, is instrumented,
# and every allocation still goes through ASan's allocator): instrumenting CGAL's templates made
# repair_cgal.cc take 110 s of user CPU instead of 37 s, the largest file of that build, and
# the test command has a time budget (docs/build.md).
set_source_files_properties(repair_cgal.cc hull_cgal.cc PROPERTIES
  COMPILE_DEFINITIONS "CGAL_USE_GMP;CGAL_USE_MPFR"
  COMPILE_OPTIONS "-frounding-math;-Wno-maybe-uninitialized;$<$<CONFIG:Sanitize>:-fno-sanitize=all>")
target_link_libraries(sfcarve_model PRIVATE gmp mpfr)
