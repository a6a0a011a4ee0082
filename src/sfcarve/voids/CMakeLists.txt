# Meshing the voids: the exact box-union distance field, colouring, volumeToMesh.
sfcarve_module(SOURCES void_sdf.cc voids.cc voids_mesh.cc
               DEPS sfcarve_geometry sfcarve_lattice OpenVDB::openvdb TBB::tbb)
