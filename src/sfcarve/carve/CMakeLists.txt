# The carve: the iteration, the goal polish, the base-cut and orientation searches, the report
# and outputs.
sfcarve_module(SOURCES carve.cc report.cc base_cut_search.cc orient_search.cc
               DEPS sfcarve_model sfcarve_optimize sfcarve_voids sfcarve_goals sfcarve_print
                    sfcarve_io nlohmann_json::nlohmann_json)
