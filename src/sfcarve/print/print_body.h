// The constant part of the print mass model (print_model.h): the moments of the uncarved print
// at infill f, B_f = f Body + (1 - f) S, where S is the outer solid layer the slicer prints
// solid whatever the infill: the perimeters of every layer's outer contour and the top and
// bottom skins.
//
// S is computed once by sampling the outer surface's signed distance field on the slicer's
// layers: layer k spans z in [ground + k h, ground + (k+1) h] (h = layer height) and is sampled
// at its middle on an xy grid of spacing s (PrintBodyOptions::sample_mm). A sample inside the
// surface belongs to S when
//   - perimeters: its distance IN THE LAYER (2-D Euclidean distance transform of the layer's
//     outside samples) is below p + s/2 (p = perimeterThicknessMm, the mass-equivalent
//     thickness; the half sample corrects the distance to the nearest outside SAMPLE, which is
//     on average s/2 beyond the contour), or
//   - top skin: the sample at the same xy is outside in one of the next top_solid_layers layers,
//   - bottom skin: ... in one of the previous bottom_solid_layers layers (below the ground is
//     outside, so the first layers are solid everywhere).
// Each sample stands for a box s x s x h. Only S is a sample sum; Body is the exact mesh
// integral. World mm throughout.
#pragma once
#include <openvdb/openvdb.h>

#include <string>

#include "sfcarve/core/moments.h"
#include "sfcarve/print/print_settings.h"

namespace sfcarve {

struct PrintBodyOptions {
  PrintSettings print;
  double ground_z = 0.0;   // z of the bed (the lowest point of the model), world mm
  double sample_mm = 0.0;  // xy sample spacing, mm; 0 = min(0.2, perimeterThicknessMm / 6)
  bool IsValid(std::string* error) const;
};

struct PrintBodyResult {
  Moments base;         // B_f = f body + (1 - f) solid_layer, world mm
  Moments solid_layer;  // S (sample sum), world mm
  Moments perimeters;   // the part of S that is perimeters (the rest is skin)
  double sample_mm = 0.0;  // xy spacing used
  int layers = 0;          // slicer layers sampled
  double seconds = 0.0;
};

// `body`: exact moments of the outer surface; `surface`: its signed distance field (< 0 inside,
// shell.h). Throws Error(kBadOptions) for invalid options. Deterministic for any thread count
// (layers are summed in order).
PrintBodyResult printBody(const Moments& body, const openvdb::FloatGrid& surface,
                          const PrintBodyOptions& options);

}  // namespace sfcarve
