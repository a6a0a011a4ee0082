// Stage 3 of verifyMesh (verify.h): printability as a slicer sees it, slice by slice.
//
// The mesh is sliced at the centre height of every layer on a pixel grid whose corner is two
// pixels below and left of the mesh's bounding box (slicer.h), and each layer n >= 1 is
// compared with layer n - 1 (layer_check.h); layer 0 rests on the bed. The per-layer defects
// are then summed over the layers and converted to world millimetres.
#pragma once
#include <cstdint>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/check/verify.h"

namespace sfcarve {

// `mesh`: indexed, with valid vertex indices and finite coordinates (verifyMesh welds and
// checks it first); outer[t] = 1 for the triangles of outer (non-void) shells, 0 for void
// shells. Only options.layer_mm, pixel_mm, max_overhang_deg and worst_layers are used; the
// options are assumed valid. Throws Error(kBadInput) when the raster would exceed 10^6 layers
// or 2 * 10^5 pixels in x or y. Parallel over layers with TBB; the result does not depend on
// the thread count. `run` is polled for a cancel once per layer.
VerifyPrint checkPrintability(const TriMesh& mesh, const std::vector<uint8_t>& outer,
                              const VerifyOptions& options, const RunContext& run);

}  // namespace sfcarve
