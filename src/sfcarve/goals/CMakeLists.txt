# The goals: objective residuals with exact Jacobians, spin axes and figures, goal checks.
sfcarve_module(SOURCES objectives.cc spin.cc
               DEPS sfcarve_geometry sfcarve_lattice sfcarve_print TBB::tbb
                    nlohmann_json::nlohmann_json)
