# From the goal to a printable structure: the continuous solve, dithering and refinement.
sfcarve_module(SOURCES solve.cc dither.cc refine.cc refine_repair.cc
               DEPS sfcarve_goals sfcarve_lattice Ceres::ceres TBB::tbb)
