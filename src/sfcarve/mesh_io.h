// Reading and writing triangle meshes (OBJ, STL ascii/binary, PLY, OFF, 3MF) into WORLD mm.
#pragma once
#include <string>
#include <vector>

#include "sfcarve/mesh.h"
#include "sfcarve/topology.h"

namespace sfcarve {

struct MeshReadOptions {
  std::string up = "z";      // which INPUT axis points up: x|y|z|-x|-y|-z; rotated onto +z
  double scale = 1.0;        // extra uniform scale applied after unit conversion
  std::string units = "mm";  // units of the input coordinates: mm|cm|m|in
  bool IsValid(std::string* error) const;
};

struct MeshReadResult {
  TriMesh mesh;                       // welded, world mm, +z up
  MeshTopology topology;              // of the welded mesh
  std::vector<std::string> warnings;  // e.g. "mesh is not closed: 12 boundary edges ..."
};

// Throws Error(kBadInput) with a one-line message naming the problem: missing/empty file,
// unknown format, malformed content, NaN/inf coordinates, no triangles, zero volume.
MeshReadResult readMesh(const std::string& path, const MeshReadOptions& options = {});

enum class MeshFormat { kStl, kObj, k3mf };
// Parses "stl" | "obj" | "3mf"; throws Error(kBadOptions) otherwise.
MeshFormat parseMeshFormat(const std::string& name);
const char* extensionOf(MeshFormat f);  // ".stl" ...

// Writes atomically (temporary + rename). Binary STL by default. Byte-for-byte deterministic.
void writeMesh(const std::string& path, const TriMesh& mesh, MeshFormat format = MeshFormat::kStl);

}  // namespace sfcarve
