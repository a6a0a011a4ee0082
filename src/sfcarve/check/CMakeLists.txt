# Independent checks: the slicer, verify (meshes), G-code analysis, section pictures.
find_package(PNG REQUIRED)  # section pictures (section.cc)
sfcarve_module(SOURCES span_raster.cc slicer.cc layer_check.cc verify.cc verify_print.cc
                       verify_report.cc gcode.cc gcode_labels.cc gcode_report.cc gcode_compare.cc
                       section.cc
               DEPS sfcarve_geometry sfcarve_io OpenVDB::openvdb PNG::PNG TBB::tbb
                    nlohmann_json::nlohmann_json)
