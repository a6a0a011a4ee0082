# The goals: the objective interface (residuals with exact Jacobians) and the fast path over
# the cells (objective.h), the goal interface (goal.h), and one file per goal: stand, spin
# (a top) and yoyo, the last two sharing spin_objective.h; spin figures and goal checks.
sfcarve_module(SOURCES objective.cc goal.cc stand.cc spin_objective.cc spin.cc yoyo.cc float.cc
                       spin_figures.cc
               DEPS sfcarve_geometry sfcarve_lattice sfcarve_print TBB::tbb
                    nlohmann_json::nlohmann_json)
