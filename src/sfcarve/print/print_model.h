// The mass model of an FDM print as a slicer prints it (closed form in the cell integrals).
//
// A slicer (PrusaSlicer 2.5) does not print the interior solid: every contour of every layer,
// the outer surface and the void walls alike, gets `perimeters` loops of extrusion, the layers
// under up-facing and above down-facing outer surfaces are solid ("skins"), and the rest is
// sparse infill of density f. Density field (mass per unit volume relative to solid plastic):
//   1 on the outer solid layer S (perimeters + skins of the outer surface),
//   1 on the solid layer E \ V around every void V, 0 in V,
//   f elsewhere inside.
// So with the all-infill-plus-outer-layer body  B_f = f Body + (1 - f) S  (print_body.h) the
// carved print has moments
//     M = B_f - sum_cells R(cell),    R = V - (1 - f) E              (removed moments)
// where V is the cell's hollow box (integrals.h) and E is V grown by the perimeter layer p'
// on every face, clamped to the cell: E's offsets are max(offset - p', 0). Clamping keeps the
// E of neighbouring cells disjoint, so a wall between two voids thinner than 2 p' is entirely
// solid (as the slicer prints it), and an opened face (offset 0) has no perimeter. A cell
// without a void (solid in the solid model) has R = 0: it is infill. f = 1 gives R = V
// exactly (the solid model, hollowBoxMoments itself).
//
// Units and spaces: offsets, tau and p' in LATTICE units along the cell axis (a perpendicular
// thickness t mm is t / delta lattice units, lattice_geometry.h); moments world mm as
// integrals.h (or relative to `ref`).
//
// Perimeters across a face (the neighbour-aware model used for every exact figure). The solid
// layer around a void does not stop at its cell's face: where the void's wall t on face k is
// thinner than p', its perimeters reach p' - t into the face neighbour. So the exact model adds,
// in every carvable cell c, a slab of thickness s_k = clamp(p' - t_nb, 0, 1) along face k for
// each face neighbour that has a void and whose wall on the shared face t_nb is present (face
// material > 0; an opened face joins the voids and has no perimeter). With B_s = the cell
// without its slabs (a box with offsets s_k),
//     R_c = V - (1 - f) (C - B_s + B_s n E)        (C = the cell; B_s n E: offsets max(s, e))
// i.e. the solid part of the cell is C minus its infill B_s \ E minus V: overlapping slabs and
// solid layers are counted once. Without slabs this is V - (1 - f) E; a cell without a void
// gets (1 - f)(C - B_s) of solid. Neglected: perimeters reaching across edges and corners
// (diagonal neighbours), and the slicer rule that infill regions below
// solid_infill_below_area (PrusaSlicer: 70 mm^2 per layer) are solid (measured: no effect on
// the carved tower, whose infill regions are connected and larger).
//
// Solid caps (measured on PrusaSlicer 2.5 G-code of carved towers: the dominant missing term).
// The faces of this lattice are inclined, so a void's section changes on every layer; the
// up-facing (top) and down-facing (bridge) strips this leaves on a layer are narrower than a
// layer's horizontal step (h tan(alpha)) and lie inside the void's own perimeters, except at
// the void's lowest and highest points: the layer under the lowest point has its first section
// as a top surface and the layer over the highest point its last section as a bridge, with no
// perimeters around them. The slicer grows every top / bottom / bridge surface by a fixed 3 mm
// into the layer's infill region (EXTERNAL_INFILL_MARGIN) and prints it solid, then repeats it
// on the next top_solid_layers - 1 layers down (top) or bottom_solid_layers - 1 layers up
// (bridge). So every void has two solid pucks, 3 mm and more in radius: T_top =
// top_solid_layers h thick under its lowest point and T_bot = bottom_solid_layers h over its
// highest point. The model: the horizontal bands z in [z_low - T_top, z_low] and [z_high,
// z_high + T_bot] are solid across the void's own cell and its six face neighbours (a 3 mm
// margin spans a face neighbour's section at the cell sizes used with sparse infill), where
// those cells are otherwise infill: in cell c, with X = C - B_s + B_s n E its solid-or-void
// part (above) and U the union of the bands of its own and its face neighbours' voids,
//     R_c = V - (1 - f) (X + (B_s n U) - (B_s n E n U))
// (B_s n U: boxBandMoments of the box B_s over each merged band; exact).
//
// Non-carvable neighbours. The cells next to the carvable ones (the band between them and the
// outer perimeters, up to a cell thick) are not in the grid, so no cell evaluation counts what
// a void makes solid there; the optimiser puts its voids exactly there (at the edge of the
// carvable region). So a cell with a void also removes, for each face k whose neighbour N_k
// is not carvable (nb[k] == nullptr),
//     - (1 - f) (P_k + (N_k n U_own) - (P_k n U_own)),   P_k = the slab of N_k along the shared
// face, max(p' - t_k, 0) thick (t_k = own wall on face k), U_own = the own void's caps. N_k is
// taken whole: it may reach outside the body or into the outer solid layer S (counted twice
// there), and two voids next to the same non-carvable cell both count their caps in it (their
// union is not local).
//
// Neglected: the pucks'
// reach beyond the face neighbours (edge and corner neighbours at the band's height, so the
// model counts part of each puck), their limit to 3 mm where a face neighbour is wider,
// layer quantisation (the bands start at a layer boundary in the print), the bridge flow's
// own density (thick bridges), and the caps inside merged cavities (a void whose lowest point
// opens into the void below gets none in the print). The continuous solve's uniform factors
// (cellFactors) do not have the caps; dither, refine and every reported figure do.
//
// Cura (PrintSettings::slicer "cura"; measured on CuraEngine 4.13 G-code, docs/method.md
// section 15.1). Walls: K loops of rectangular beads (E per mm = w h / filament area), so the
// mass-equivalent thickness is K w. Skins: a region of a layer under air on any of the next
// top_layers layers (over air on any of the bottom_layers layers below) is a skin, grown into
// the infill (top/bottom_skin_expand_distance) but not into walls; strips narrower than the skin
// removal width are dropped, which on inclined faces leaves only the void's lowest and highest
// points. Between the lattice's voids the infill region is mostly other voids' walls, so the
// growth adds little: a void's caps are its own section T above its lowest point (below its
// highest), i.e. the void box moved down by T_top within [z_low - T_top, z_low] and up by T_bot
// within [z_high, z_high + T_bot], less its overlap with the void's own perimeter box E. A cap
// is counted whole for its own void (no reach into face neighbours, no 3 mm margin). Neglected:
// the growth (an isolated void's caps are grown by the 1 mm expand distance; in a carve the
// model with the growth over-predicted the printed volume by 23%, without it within 2.3%), the
// caps' overlap with other voids' solid and the engine's extra infill under skin edges
// (skin_edge_support_thickness).
//
// Perimeter thickness. A PrusaSlicer line of width w and height h extrudes h (w - h (1 - pi/4))
// mm^3 per mm (its Flow model: a rectangle with semicircular ends), so K loops are the mass of a
// solid layer p = K (w - h (1 - pi/4)) mm thick, measured HORIZONTALLY in the layer. A lattice
// face is inclined (alpha from vertical), so the layer is p * |n_xy| thick perpendicular to it
// (n = the face's unit normal; |n_xy| = cos(alpha) for the faces of this lattice): p' =
// p |n_xy| / delta.
#pragma once
#include <Eigen/Core>
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "sfcarve/lattice/cell_grid.h"
#include "sfcarve/lattice/lattice_geometry.h"
#include "sfcarve/core/moments.h"
#include "sfcarve/print/print_settings.h"
#include "sfcarve/lattice/structure.h"

namespace sfcarve {

// Cura's settings as the test and docs slice with (CuraEngine 4.13 with the GUI's resolved values
// for an Ender 3 at 0.2 mm): 2 walls of 0.4 mm, 4 top and 4 bottom layers, 0.2 mm layers,
// pattern grid (lines at fill 1). slicer = "cura".
PrintSettings curaDefaults(double infill_fraction = 1.0);

// Cura's sparse infill fraction from its settings: lines per layer (grid 2, triangles /
// trihexagon / cubic / cubicsubdiv 3, tetrahedral / quarter_cubic 2, lightning 1.6 as in
// fdmprinter.def.json, others 1) x line_width / infill_line_distance, at most 1.
double curaInfillFraction(const std::string& pattern, double line_width_mm,
                          double line_distance_mm);
// The lines per layer of that rule (grid 2, ...): infill_line_distance = lines x w / fraction.
double curaLinesPerLayer(const std::string& pattern);

// PrusaSlicer 2.5's built-in print settings (what `prusa-slicer --export-gcode` uses without a
// config file; `prusa-slicer --help-fff`): 3 perimeters, 0.45 mm lines (1.125 x the 0.4 mm
// nozzle), 3 top and 3 bottom solid layers, 0.3 mm layers, fill pattern "stars" (rectilinear
// at fill 1, which stars cannot print). `infill_fraction` is set by the caller (default 1).
PrintSettings prusaSlicerDefaults(double infill_fraction = 1.0);

// Reads a slicer config (key = value lines; '#' / ';' comments, [section] lines skipped) into
// *settings, by settings->slicer:
//   prusaslicer (.ini): fill_density ("20%" or 0.2), perimeters, perimeter_extrusion_width
//     (else extrusion_width; "0" keeps the default, "N%" is relative to the layer height),
//     top_solid_layers, bottom_solid_layers, layer_height, first_layer_height (mm or "N%" of
//     the layer height), fill_pattern.
//   cura (a profile's resolved values, e.g. the [values] of a .inst.cfg): layer_height,
//     layer_height_0,
//     wall_line_count, line_width (wall_line_width_x / wall_line_width take precedence),
//     top_layers, bottom_layers, infill_pattern, infill_sparse_density (percent), and
//     infill_line_distance (then the fraction is curaInfillFraction's, as the engine prints
//     it). A formula ("=...") is refused: give the resolved value.
// Keys not present keep their value. Throws Error(kBadInput) for an unreadable file or a
// malformed value of one of these keys.
void readSlicerConfig(const std::string& path, PrintSettings* settings);

// The same for "key=value" texts one by one (`source` names them in messages).
void applySlicerSettings(const std::vector<std::pair<std::string, std::string>>& values,
                         const std::string& source, PrintSettings* settings);

// Mass-equivalent horizontal thickness of the perimeters, mm: K (w - h (1 - pi/4)); Cura: K w.
double perimeterThicknessMm(const PrintSettings& ps);
// Geometric depth of the perimeter loops from the contour, mm: K w (>= perimeterThicknessMm).
double perimeterDepthMm(const PrintSettings& ps);
// Vertical thickness of the top / bottom skins, mm: layers x layer height.
double topSkinMm(const PrintSettings& ps);
double bottomSkinMm(const PrintSettings& ps);
// The outer wall kept uncarved must be at least this thick (mm) when f < 1, so that no void's
// solid layer overlaps the outer perimeters or skins: max(K w, top skin, bottom skin).
double minShellForPrintMm(const PrintSettings& ps);

// Smallest cell edge (mm, two significant digits, rounded up) for carving at infill f < 1: the
// void of a cell with the thinnest walls (t_min perpendicular) is at least as wide as the
// perimeters on both of its sides, delta - 2 t_min >= 2 p (p = perimeterThicknessMm). Smaller
// voids are swallowed by their own perimeters (p' >= 1/2 - tau_min: the whole cell is solid but
// the void) and can only add mass; large voids, and cavities merged through opened faces,
// remove infill. 0 for f = 1.
double minCellForPrintMm(const PrintSettings& ps, double t_min_mm, double alpha_deg);

// The model in the units of the closed forms.
struct PrintModel {
  double infill = 1.0;    // f in [0, 1]; 1 = solid (the removed moments are the voids)
  double wall_lat = 0.0;  // p', LATTICE units: solid layer around a void, perpendicular to a face
  double wall_mm = 0.0;   // p' * delta, mm (perpendicular)
  // Vertical thickness of the solid caps (see "Solid caps"), world mm: under a void's lowest
  // point (top_solid_layers x layer height) and over its highest point (bottom_solid_layers x
  // layer height). 0 = no caps (the perimeter-only model).
  double cap_below_mm = 0.0;
  double cap_above_mm = 0.0;
  // Cura's caps (see "Cura"): the void box moved by the cap thickness; false: PrusaSlicer's
  // bands across the face neighbours.
  bool cura_caps = false;
  bool solid() const { return !(infill < 1.0); }

  // p' = perimeterThicknessMm(ps) * |n_xy| / delta with n the unit normal of face u_0 = 0;
  // caps topSkinMm(ps) below and bottomSkinMm(ps) above every void (0 when solid).
  static PrintModel make(const PrintSettings& ps, const LatticeGeometry& geom);
};

// Moments of the lattice box [lo, hi] (lattice coordinates) intersected with the horizontal
// band z1 <= z <= z2 (world mm), relative to `ref`: exact (inclusion-exclusion of the 8 corner
// simplices cut by the plane z = const). Zero for an empty box or band. Requires no lattice
// edge to be horizontal (A(2, i) != 0; true for alpha in (0, 60]).
Moments boxBandMoments(const LatticeGeometry& geom, const Eigen::Vector3d& lo,
                       const Eigen::Vector3d& hi, double z1, double z2,
                       const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

// Removed moments R = V - (1 - f) E of `cell` with per-face offsets `off`, the cell alone (no
// perimeters from its neighbours, no caps). Zero when the cell has no void. pm.solid(): exactly
// hollowBoxMoments(geom, cell, off, ref).
Moments removedMoments(const LatticeGeometry& geom, const Ijk& cell, const FaceOffsets& off,
                       const PrintModel& pm, const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

// Neighbour-aware removed moments of `cell` (see "Perimeters across a face"): nb[k] are the
// offsets of the face neighbour across face k (k = 2a: at -e_a, its wall is nb[k][2a+1];
// k = 2a+1: at +e_a, its wall is nb[k][2a]), nullptr when it is not carvable. Includes the
// solid caps of the cell's own void and of its face neighbours' voids. pm.solid(): exactly
// hollowBoxMoments(geom, cell, off, ref).
Moments removedMoments(const LatticeGeometry& geom, const Ijk& cell, const FaceOffsets& off,
                       const std::array<const FaceOffsets*, 6>& nb, const PrintModel& pm,
                       const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

// Uniform offset tau: with w = 1 - 2 tau, W = 1 - 2 max(tau - p', 0), D = |det A|, c = centre,
//   R.v = D g3, R.p = R.v c, R.pp = R.v c c^T + D g5 A A^T / 12,
//   g3 = w^3 - (1 - f) W^3,  g5 = w^5 - (1 - f) W^5     (0 when tau >= 1/2: no void).
Moments removedMoments(const LatticeGeometry& geom, const Ijk& cell, double tau,
                       const PrintModel& pm, const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

// Volume factors of the uniform cell as the continuous solve sees them (objective.h): g3, g5
// above and their derivatives in tau, for tau in [0, 1/2] with w = max(0, 1 - 2 tau) — at
// tau = 1/2 this is the limit of a vanishing void (its solid layer remains: g3 = -(1-f)(2p')^3
// when p' < 1/2), not the solid cell of the exact model. Piecewise: W is constant (1) for
// tau <= p' and the derivative has a kink at tau = p' (one-sided: the tau > p' branch only for
// tau > p').
//   dg3 = -6 w^2 + 6 (1 - f) W^2 [tau > p'],  dg5 = -10 w^4 + 10 (1 - f) W^4 [tau > p'].
struct CellFactors {
  double g3 = 0.0, g5 = 0.0, dg3 = 0.0, dg5 = 0.0;
};
CellFactors cellFactors(double tau, const PrintModel& pm);

// d/dtau of removedMoments(geom, cell, tau, pm, ref) for tau < 1/2 (units per lattice unit):
// dv = D dg3, dp = dv c, dpp = dv c c^T + D dg5 A A^T / 12. Zero for tau >= 1/2.
Moments removedMomentsDerivative(const LatticeGeometry& geom, const Ijk& cell, double tau,
                                 const PrintModel& pm,
                                 const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

// Sum of the neighbour-aware removedMoments over every cell of `s` (cell order;
// deterministic). pm.solid(): exactly voidMoments(s, ref). Throws Error(kInternal) for an
// offsets/grid size mismatch.
Moments removedMoments(const Structure& s, const PrintModel& pm,
                       const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

}  // namespace sfcarve
