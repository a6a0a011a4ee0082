# How the model is printed: print settings and the sparse-infill mass model.
sfcarve_module(SOURCES print_model.cc print_body.cc slicer_config.cc DEPS sfcarve_lattice OpenVDB::openvdb TBB::tbb)
