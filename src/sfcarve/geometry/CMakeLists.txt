# Mesh geometry: moments and contact (body), mesh clean-up and topology, the planar base cut.
sfcarve_module(SOURCES body.cc contact_section.cc mesh_cleanup.cc topology.cc base_cut.cc DEPS sfcarve_core TBB::tbb)
