# Errors, cancellation and progress, atomic files, child-process isolation, text formatting,
# the triangle mesh and moment types; detail/: internal code (parallel blocks, large tables,
# OpenVDB / Ceres cancel adapters).
sfcarve_module(SOURCES error.cc cancel.cc huge_pages.cc progress.cc isolate.cc atomic_file.cc
               format_text.cc
               DEPS Eigen3::Eigen)
