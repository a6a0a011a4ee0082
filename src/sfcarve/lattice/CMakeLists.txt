# The sheared lattice: geometry, cells, per-face structure, closed-form box integrals, the
# support rule, classification of cells against the shell.
sfcarve_module(SOURCES lattice_geometry.cc integrals.cc support.cc lattice.cc
               DEPS sfcarve_core OpenVDB::openvdb TBB::tbb)
