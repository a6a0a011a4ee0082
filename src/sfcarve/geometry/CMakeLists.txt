# Mesh geometry: moments and contact (body), hydrostatics, mesh clean-up and topology, the planar
# base cut.
sfcarve_module(SOURCES body.cc contact_section.cc hydrostatics.cc mesh_weld.cc mesh_faces.cc
                       mesh_simplify.cc topology.cc base_cut.cc
               DEPS sfcarve_core TBB::tbb nlohmann_json::nlohmann_json)
