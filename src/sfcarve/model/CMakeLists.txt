# The model to carve: read, cut, estimate, shell level set and lattice classification.
sfcarve_module(SOURCES shell.cc prepare.cc estimate.cc
               DEPS sfcarve_io sfcarve_geometry sfcarve_lattice OpenVDB::openvdb TBB::tbb)
