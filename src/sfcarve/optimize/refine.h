// Post-dither refinement (paper roadmap, "better dithering"): a deterministic, strictly
// energy-decreasing local search on a printable, support-free Structure (structure.h).
//
// Dithering (dither.h) does not look at the objective: it opens every ghost face it can in a
// fixed DFS order (refusing a whole set of faces when any one would leave a wall floating),
// sets every other ghost wall to tau_min and keeps the continuous tau elsewhere. Starting from
// that, refine() applies single moves, each evaluated EXACTLY with the closed-form box moments
// (integrals.h) and the objective (objective.h, Ceres convention energy = 0.5 |r|^2):
//
//   kOpenFace   open the present face between two hollow neighbour cells (both offsets -> 0).
//   kCloseFace  close an opened face (both offsets -> tau_min).
//   kSolidify   make a hollow cell solid (all offsets 1/2); its opened faces close, and the
//               neighbour across each of them gets offset tau_min there.
//   kHollow     hollow a solid cell with tau_min walls (support is unaffected: every face keeps
//               material > 0).
//   kThinWall   set one offset of a present face of a hollow cell that is > tau_min to tau_min.
//
// A move is accepted only if the energy decreases (by more than a relative 1e-13, so the search
// terminates) and, when it changes face presence, the support rule (support.h) still holds:
// checked incrementally with SupportState (tryOpen for openings; setPresent + allSupported +
// undo for closings), never by re-checking the whole structure. A pass scores candidate moves
// at the current state (in parallel with TBB; the scores do not depend on the thread count),
// sorts the improving ones by exact gain (ties by cell id and move kind) and applies them in
// that order, re-evaluating each against the current state. A FULL pass scores every move of
// every cell; a LOCAL pass only the moves of the cells an accepted move of the previous pass
// changed and of their face neighbours (two layers under a non-solid print model), whose
// candidate moves changed locally. (The energy is global through the moments, so other moves'
// gains change slightly too: those are picked up by the next full pass.) After a pass that
// accepted moves, but at most local_fraction x cells of them, a local pass follows; else (and
// after an accepted closing, which may make any refused opening possible) a full pass. The search
// ends when a full pass accepts nothing, or after max_passes full passes; so the result is, as
// before, a state where no single move applies (unless max_passes ends it).
//
// Compound move "open all, repair" (compound_rounds > 0, after the single moves converge):
// single moves get stuck on wall chains that hold the lower edges of downward tips of cavity
// ceilings: each face is refused when opened alone. A round (1) opens at once every face
// between two hollow cells whose opening alone would lower the energy, support ignored;
// (2) restores support bottom-up: the lowest present, unsupported face has, for each lower
// edge that no present, supported face holds, one of the edge's two (absent) holders closed
// again (tau_min both sides): the one needing fewer closings below it (bounded search of
// 2..16 levels, see refine_search.h), ties to the coplanar holder; a closed holder that is itself
// unsupported is repaired when reached (it is lower); (3) runs single-move passes again.
// The round is kept only if the exact energy is then lower than before it (else everything is
// restored) and the state is support-free; rounds repeat up to compound_rounds. So compound
// rounds can only improve on the single-move result; the output is support-free as above.
//
// Printability of the output: every offset is 0 only on an opened face (both sides 0), else
// >= tau_min; every hollow box a move creates or changes is at least
// min(min_void_width, 1 - 2 tau_min) wide on every axis (boxes it does not touch are left as
// they are). Spaces: offsets and widths in LATTICE units; moments and energies as objective.h.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sfcarve/optimize/dither.h"
#include "sfcarve/core/moments.h"
#include "sfcarve/core/run_context.h"
#include "sfcarve/goals/objective.h"
#include "sfcarve/print/print_model.h"
#include "sfcarve/lattice/structure.h"

namespace sfcarve {

enum class RefineMove : int { kOpenFace = 0, kCloseFace, kSolidify, kHollow, kThinWall };
constexpr int kNumRefineMoves = 5;
// "open_face", "close_face", "solidify", "hollow", "thin_wall".
const char* refineMoveName(RefineMove m);

struct RefineOptions {
  // Minimum printable own-wall parameter, LATTICE units, (0, 1/2] (the dithering tau_min).
  double tau_min = 0.0509174;
  // Hollow boxes created or changed by a move are at least min(min_void_width, 1 - 2 tau_min)
  // wide on every axis (LATTICE units, >= 0): the meshing limit (carve.h min_void_samples / N).
  double min_void_width = 0.0;
  // Full-scan passes (every candidate move of every cell scored), >= 1. Between two full scans
  // any number of local passes (only the cells changed by the last pass and their neighbours
  // rescored) may run; see local_passes.
  int max_passes = 30;
  // Local passes (see above). false: every pass is a full scan (the search before the local
  // passes; slower on large lattices, for comparison).
  bool local_passes = true;
  // A local pass follows a pass only when that accepted at most this fraction of the cells
  // (else a full pass follows), [0, 1].
  double local_fraction = 0.01;
  // Move kinds that may be used (indexed by RefineMove).
  std::array<bool, kNumRefineMoves> moves = {true, true, true, true, true};
  // Rounds of the compound move "open all, repair" (see above), each followed by single-move
  // passes and kept only if the energy dropped (the first round that does not pay ends them);
  // >= 0, 0 = single moves only. Needs kOpenFace and kCloseFace enabled.
  int compound_rounds = 2;
  // With a RefineHistory: a round is also skipped when its input differs from a remembered
  // rejected input in at most this fraction of the cells (differing offsets), [0, 1). The
  // carve iterations after the first re-enter refine with inputs a few hundred cells from the
  // one whose round was rejected (234 of 1.2M cells on the scan-like sample: the report's
  // compound.skipped_cells), and those rounds are rejected again at the full cost of a round. 0: skip exact repeats only (the
  // result is then that of a run without history).
  double near_repeat_fraction = 1e-3;
  // Mass model (print_model.h): every box a move changes is scored by its removed moments
  // R = V - (1 - f) E, `body` is then the uncarved print. Default solid: R = V, as above.
  PrintModel print;

  bool IsValid(std::string* error) const;
};

struct RefineResult {
  int passes = 0;        // all passes: full_passes + local_passes
  int full_passes = 0;   // passes that scored every cell
  int local_passes = 0;  // passes that scored only the dirty cells
  int64_t cells_scored = 0;  // summed over passes: cells whose candidate moves were scored
  std::array<int64_t, kNumRefineMoves> tried{};     // per kind: moves re-evaluated for applying
  std::array<int64_t, kNumRefineMoves> accepted{};  // per kind
  std::array<int64_t, kNumRefineMoves> refused_support{};  // per kind: improving but refused
  int64_t moves_tried = 0, moves_accepted = 0;  // sums over kinds
  int64_t compound_tried = 0, compound_accepted = 0;  // "open all, repair" rounds
  int64_t compound_opened = 0, compound_closed = 0;   // faces, summed over rounds tried
  // Rounds not run because a RefineHistory held the same input as a round that did not pay
  // (it would be rejected again: same result, no work), or a near repeat of it
  // (near_repeat_fraction).
  int64_t compound_skipped = 0;
  // For a skipped round: the cells whose offsets differ between its input and the remembered
  // one (0: an exact repeat); -1 when no round was skipped.
  int64_t compound_skipped_cells = -1;
  double energy_before = 0.0;  // energy(body, input structure, objective), 0.5 |r|^2
  double energy_after = 0.0;   // energy(body, output structure, objective) <= energy_before
  int64_t face_evaluations = 0;  // incremental support re-checks (SupportState work counter)
  double seconds = 0.0;          // wall time of refine()
};

// Memory of refine() calls on the same problem (the carve iterations: same body, objective,
// options and grid): the input states of compound rounds that did not pay. A round is a
// deterministic function of its input state, so refine() skips a round whose input equals a
// remembered one (counted in compound_skipped): with near_repeat_fraction 0 the output is the
// same as without a history. With near_repeat_fraction > 0 it also skips a round whose input
// is that close to a remembered one (a near repeat), which may leave out a round that would
// have paid. refine() clears the history when body, objective, options or grid differ from its
// last call.
class RefineHistory {
 public:
  // Rejected round inputs kept (the most recent ones).
  static constexpr size_t kMaxKept = 2;

 private:
  friend RefineResult refine(const Moments&, const Objective&, Structure*,
                             const RefineOptions&, RefineHistory*, const RunContext&);
  std::vector<double> key_;                       // body, objective, options, grid of the calls
  std::vector<std::vector<FaceOffsets>> rejected_;  // oldest first
};

// Refines *s in place (same grid). body: WORLD moments of the solid body (outer mesh); the
// carved object is body - voidMoments(*s). Requires *s to be support-free (else throws Error
// kBadInput); the output is support-free and its energy is never higher (if rounding made the
// exactly recomputed energy higher, *s is restored and energy_after = energy_before).
// Throws Error kBadOptions for invalid options. Deterministic for any thread count.
// history (may be null): see RefineHistory; the result does not depend on it when
// options.near_repeat_fraction is 0. `run` is polled
// for a cancel once per pass; the full scans are counted on a WorkMeter.
RefineResult refine(const Moments& body, const Objective& objective, Structure* s,
                    const RefineOptions& options, RefineHistory* history = nullptr,
                    const RunContext& run = RunContext());

// Same on a dithering result: refines d->structure and then recomputes d->opened_faces,
// d->num_opened_faces, d->cavity and d->num_cavities from the refined structure (an opened face
// = an interior face with material 0; relabelCavities in dither.h), so the result can be
// passed as `previous` to the next dither(). Other counters of *d (ghosts, seeds, refusals,
// ...) describe the dithering only.
RefineResult refine(const Moments& body, const Objective& objective, DitherResult* d,
                    const RefineOptions& options, RefineHistory* history = nullptr,
                    const RunContext& run = RunContext());

}  // namespace sfcarve
