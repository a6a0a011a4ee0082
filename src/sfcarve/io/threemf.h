// The 3MF package sfcarve writes: the mesh plus the print settings in the form PrusaSlicer reads.
//
// A 3MF file is a zip archive. Ours holds, in this order:
//   [Content_Types].xml, _rels/.rels, 3D/3dmodel.model (3MF core spec 2015/02, one object,
//   id 1, millimetres, coordinates "%.9g"), and Metadata/Slic3r_PE_model.config: the
//   per-object configuration of PrusaSlicer (2.4 and later read it, also when a 3MF from
//   another program is opened; PrusaSlicer's own 3MF export writes the same file). Per-object
//   settings override the printer profile and the command line for that object, so the model
//   is printed with the settings it was optimised for, whatever profile the user slices with.
//   PrusaSlicer does not list per-object overrides in the configuration block at the end of
//   its G-code (that block is the global configuration); the G-code itself follows them.
//
// Determinism: entries are deflated with zlib (raw deflate, level 6) and stamped 1980-01-01
// 00:00, so the same mesh and settings give the same bytes (for a given zlib build).
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/print/print_settings.h"

namespace sfcarve {

// The whole 3MF package. The object has no name of its own: PrusaSlicer names it after the
// 3MF file, so the bytes do not depend on the file name. Throws Error(kBadOptions) for
// invalid settings, Error(kIo) for a mesh too large for a zip archive without zip64 (4 GiB).
// Settings for slicer "cura" are not carried (no PrusaSlicer config; Cura reads none).
std::string threeMfBytes(const TriMesh& mesh, const PrintSettings& print);

// Metadata/Slic3r_PE_model.config for one object with id 1 made of `triangles` triangles.
// Keys written (PrusaSlicer 2.5 names): fill_density ("100%"), fill_pattern, perimeters,
// top_solid_layers, bottom_solid_layers, top_solid_min_thickness and
// bottom_solid_min_thickness (0, so the layer counts are exact), layer_height,
// extrusion_width, perimeter_extrusion_width and external_perimeter_extrusion_width (the
// shell thickness depends on them).
std::string prusaModelConfig(size_t triangles, const PrintSettings& print);

// A zip archive of the given (name, content) entries, deflated, DOS time 1980-01-01 00:00.
std::string zipArchive(const std::vector<std::pair<std::string, std::string>>& entries);

// CRC-32 (IEEE 802.3, as zip uses it) of `data`.
uint32_t crc32Of(const std::string& data);

}  // namespace sfcarve
