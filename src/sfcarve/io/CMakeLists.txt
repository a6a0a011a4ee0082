find_package(ZLIB REQUIRED)  # 3MF zip entries (threemf.cc)
# Reading and writing meshes (STL, PLY, OBJ, OFF, 3MF) and OpenVDB files.
sfcarve_module(SOURCES mesh_io.cc mesh_readers.cc threemf.cc vdb_io.cc
               DEPS sfcarve_geometry sfcarve_lattice sfcarve_print assimp::assimp ZLIB::ZLIB
                    OpenVDB::openvdb)
