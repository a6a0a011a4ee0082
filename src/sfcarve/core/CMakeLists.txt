# Errors, the run context (cancellation, progress, temporary files), atomic files, child-process
# isolation, text formatting, the triangle mesh and moment types; detail/: internal code
# (parallel blocks, large tables, OpenVDB / Ceres cancel adapters).
sfcarve_module(SOURCES error.cc run_context.cc huge_pages.cc isolate.cc atomic_file.cc
               format_text.cc
               DEPS Eigen3::Eigen)
