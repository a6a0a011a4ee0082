// Reading and writing triangle meshes (OBJ, STL ascii/binary, PLY, OFF, 3MF) into WORLD mm.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/run_context.h"
#include "sfcarve/print/print_settings.h"
#include "sfcarve/geometry/topology.h"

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
// Throws Error(kBadOptions) when !options.IsValid().
// Details: the format is chosen by extension (.obj .stl .ply .off .3mf, any case); node
// transforms of the file are applied; points and lines are ignored; exact duplicate positions
// are welded (weldVertices, tol 0) after assimp converted them to float. Units written inside
// a file (3MF) are ignored: pass options.units. A mesh whose total signed volume is negative
// (inside out) is flipped, with a warning. Open / non-manifold / misoriented meshes and
// zero-area triangles give warnings, not errors. `run`: the cancel state polled around the
// child-process probe (isolate.h).
MeshReadResult readMesh(const std::string& path, const MeshReadOptions& options = {},
                        const RunContext& run = RunContext());

// The linear map readMesh applies to file coordinates: units, then scale, then the up
// rotation (a proper rotation, so orientation is kept). Also used for .vdb inputs.
Eigen::Matrix3d readTransform(const MeshReadOptions& options);

enum class MeshFormat { kStl, kObj, k3mf };
// Parses "stl" | "obj" | "3mf"; throws Error(kBadOptions) otherwise.
MeshFormat parseMeshFormat(const std::string& name);
const char* extensionOf(MeshFormat f);  // ".stl" ...

// Writes atomically (temporary + rename). Binary STL by default. Byte-for-byte deterministic.
// STL: float32 coordinates, fixed 80-byte header. OBJ: "%.9g" coordinates below 1e4 mm in
// magnitude, "%.17g" (every double exactly) from 1e4 mm on. 3MF (threemf.h): the same
// coordinates as OBJ, and the print settings `print` as PrusaSlicer per-object config
// (Metadata/Slic3r_PE_model.config), so the slicer prints the model with the infill it was
// optimised for. STL and OBJ carry no settings and ignore `print`.
// Throws Error(kIo) when the file cannot be written (e.g. the directory does not exist),
// Error(kBadOptions) for invalid print settings (3MF only). The temporary is registered in
// `run` (atomic_file.h).
void writeMesh(const std::string& path, const TriMesh& mesh, MeshFormat format = MeshFormat::kStl,
               const PrintSettings& print = PrintSettings(), const RunContext& run = RunContext());

// The largest rounding (half the step between representable values), mm, that `format` applies
// to a coordinate of magnitude `abs_mm`: float32 for STL (0.5 mm at 1e7 mm, 4 mm at 1e8 mm),
// 9 significant digits below 1e4 mm and double precision above for OBJ and 3MF.
double meshCoordinateRoundingMm(MeshFormat format, double abs_mm);

// Text for the text formats: "%.9g" below 1e4 mm, "%.17g" from there on (see writeMesh).
std::string formatMeshCoordinate(double v);

}  // namespace sfcarve
