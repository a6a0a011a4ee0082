// The exact support rule (docs/method.md section 8), on a Structure (structure.h), strict at the
// boundary of the carvable region (below).
//
// All indices are LATTICE index space (cell (i,j,k) is the unit cube [i,i+1]x[j,j+1]x[k,k+1]).
// Build direction: every lattice basis vector points upward, so a face's lowest vertex is its
// lattice-space minimum corner, and the height order of faces follows i+j+k of that vertex.
//
// NO "GROUNDED EDGE" SHORTCUT (docs/method.md section 8.2; docs/method-notes.md item 1). A rule
// that counts "an edge as grounded when any of the four cells around it is not a carvable cell"
// and "everything not carvable (the shell) as supported" is unsound: a NON-carvable cell C(v)
// (solid shell-region material) whose three lower neighbours C(v - e_a) are carvable and opened
// into one cavity with the cells below them is a downward-pointing tip over a void; every edge
// of its lower faces F_a(v) would be "grounded" because C(v) is not carvable, yet a slicer sees
// an island appearing in mid-air. It happens along the whole top of a carved model (the
// staircase of non-carvable cells above the carvable region). What we do instead:
//   - Faces with NO carvable side are the shell: present and supported (unchanged).
//   - Faces with EXACTLY ONE carvable side ("boundary faces") are present (unchanged) but are
//     evaluated like interior faces: each lower edge must be held by a present, supported face.
//   - There is no "grounded edge" clause any more: support comes only through holder faces and
//     bottoms out at shell faces. At a floor (C(v - e_a) not carvable) both edges of F_a(v) have
//     a holder that is a face of C(v - e_a) itself (F_c(v - e_a), F_b(v - e_a)), which is always
//     present, so a floor face can only fail if a face below it already fails. Every structure
//     with all faces present (uniform tau > 0, solid) is support-free by induction on i+j+k.
//
// The rule (as implemented):
//   F_a(v): face of plane u_a = v_a with lowest vertex v; it spans e_b and e_c (b, c the other
//     two axes) and separates cells C(v - e_a) and C(v). Its lower edges are (v, e_b), (v, e_c).
//   Present: Structure::faceMaterial(a, v) > 0, or either side is not a carvable cell.
//   Lower edge (v, e_b) of F_a(v) is held from below by F_a(v - e_c) or F_c(v - e_a);
//   lower edge (v, e_c) by F_a(v - e_b) or F_b(v - e_a).
//   Shell faces (no carvable side): present and supported.
//   Other faces: supported when each lower edge is held by a present, supported face.
//   Support-free: every present face is supported. A face can therefore neither have a free
//   lower edge (a 49 deg overhang) nor hang from its lowest vertex alone.
//
// Two implementations that do not share code:
//   isSupportFree(): the independent full checker (one pass in increasing i+j+k). Ground truth.
//   SupportState: incremental state for dithering; opens faces and re-checks only the faces
//   above them (worklist in increasing i+j+k), with undo.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "sfcarve/lattice/cell_grid.h"
#include "sfcarve/core/detail/default_init.h"
#include "sfcarve/lattice/structure.h"

namespace sfcarve {

// F_axis(v): the face of plane u_axis = v_axis whose lowest vertex is lattice vertex v (index
// space); it lies between cells C(v - e_axis) (below) and C(v) (above).
struct Face {
  int axis = 0;  // 0, 1, 2 = u1, u2, u3
  Ijk v = Ijk::Zero();
  bool operator==(const Face& o) const { return axis == o.axis && v == o.v; }
  bool operator!=(const Face& o) const { return !(*this == o); }
};
// Order by (i+j+k of v, i, j, k, axis): the evaluation order of the rule.
bool faceLess(const Face& a, const Face& b);

// Sorts `faces` by faceLess. Linear (a stable counting sort by i+j+k) when they are given in
// increasing (i, j, k, axis) order, e.g. by cell id of a sorted CellGrid and then axis; falls
// back to std::sort otherwise. Same result either way.
void sortFacesByLevel(std::vector<Face>* faces);

// The independent full checker. Evaluates every face touching at least one carvable cell of
// s.grid, in increasing i+j+k. Returns true when every present face is supported. When
// `unsupported` is given it receives every present, unsupported face, sorted by faceLess.
// Cost O(F log F) for F faces; meant for tests and final verification, not per trial.
bool isSupportFree(const Structure& s, std::vector<Face>* unsupported = nullptr);

// Incremental support state over the faces of a grid that touch a carvable cell: "interior"
// faces (carvable cells on both sides; presence can change) and "boundary" faces (exactly one
// carvable side; always present, but their support is tracked since opening an interior face
// below can unsupport them). Shell faces are not stored (always present and supported). Holds,
// per tracked face, whether it is present and whether it is supported (supported is kept exact
// for absent faces too, so closing a face again is also exact).
//
// Slots (n = grid size): face F_a(v) with C(v) carvable has slot 3 * id(C(v)) + a (interior
// when C(v - e_a) is carvable too, else a boundary "floor"); face F_a(v) with only C(v - e_a)
// carvable has slot 3 * n + 3 * id(C(v - e_a)) + a (a boundary "ceiling"). Other slots in
// [0, 6n) are unused.
class SupportState {
 public:
  // Presence from s (faceMaterial > 0); support by one full pass. s.grid must stay alive.
  explicit SupportState(const Structure& s);

  const CellGrid& grid() const { return *grid_; }
  // Slot of an interior face, or -1 when either side is not carvable.
  int32_t slot(const Face& f) const;
  // Slot of an interior or boundary face, or -1 for a shell face.
  int32_t trackedSlot(const Face& f) const;
  // True for interior slots (the only ones setPresent()/tryOpen() accept).
  bool interior(int32_t slot) const { return kind_[size_t(slot)] == kInterior; }
  Face face(int32_t slot) const;
  // Slot of the face between face-adjacent carvable cells `c0` and `c1` (ids), or -1.
  int32_t slotBetween(int32_t c0, int32_t c1) const;
  // Face neighbours of cell `c` (id): ids of c - e0, c + e0, c - e1, c + e1, c - e2, c + e2,
  // or -1 where not carvable.
  const std::array<int32_t, 6>& neighbors(int32_t c) const { return nbr_[size_t(c)]; }

  bool present(int32_t slot) const { return present_[size_t(slot)] != 0; }
  bool supported(int32_t slot) const { return supported_[size_t(slot)] != 0; }
  // Number of tracked (interior or boundary) faces that are present and not supported.
  int64_t numUnsupported() const { return num_unsupported_; }
  bool allSupported() const { return num_unsupported_ == 0; }
  // Present, unsupported faces, sorted by faceLess.
  std::vector<Face> unsupportedFaces() const;

  // Sets presence of the given interior slots (invalid slots throw Error kInternal) and
  // propagates support upward to every face whose status changes. Opening (false) can only
  // remove support; closing (true) can only add it (and the closed face itself may be
  // unsupported). Starts a new undo record. Returns allSupported() afterwards.
  bool setPresent(const std::vector<int32_t>& slots, bool present);
  bool open(const std::vector<int32_t>& slots) { return setPresent(slots, false); }
  // Appends to *out the slots whose presence or support the last setPresent()/open()/tryOpen()
  // changed (the undo record; a slot may appear twice).
  void lastChanged(std::vector<int32_t>* out) const {
    for (const Change& c : log_) out->push_back(c.slot);
  }
  // Reverts the last setPresent()/open() (one level; no-op when already undone).
  void undo();

  // Opens `slots` and keeps the opening only if no face that was present and supported
  // becomes unsupported; otherwise reverts it and returns false. Stops propagating at the
  // first such face, so a refusal costs no more than the faces it visits. This is the
  // "no wall becomes floating" test of the dithering DFS.
  bool tryOpen(const std::vector<int32_t>& slots);

  // What tryOpen({slot}) would return, without changing the state (only the work counter):
  // opening one face changes the support of its dependents only, and a present one that loses
  // its support is a refusal (tryOpen stops there), so the dependents of `slot` decide. Cheaper
  // than a refused tryOpen (no log, heap or undo); an interior slot.
  bool canOpen(int32_t slot);

  // Every absent interior face (the opened ones), sorted by faceLess (sortFacesByLevel; linear
  // for a grid whose cells are sorted as CellGrid documents).
  std::vector<Face> absentFaces() const;

  // Writes the presence state into `s` (same grid): every absent interior face gets offset 0
  // on both sides; present faces are left as they are. For tests and dithering output.
  void applyOpenings(Structure* s) const;

  // Work counter: faces (interior or boundary) re-evaluated by setPresent/tryOpen since
  // construction.
  int64_t evaluations() const { return evaluations_; }

  // Holders of the lower edges of tracked slot `slot`: [0], [1] hold edge (v, e_b) (F_a(v -
  // e_c), F_c(v - e_a)), [2], [3] edge (v, e_c) (F_a(v - e_b), F_b(v - e_a)), b = a+1, c = a+2
  // (mod 3); -1 = a shell face. All -1 for unused slots.
  const std::array<int32_t, 4>& holders(int32_t slot) const { return holders_[size_t(slot)]; }

  // Tracked faces this face holds (F_a(v + e_y), F_y(v + e_y), y != a), or -1: the inverse of
  // holders().
  const std::array<int32_t, 4>& dependents(int32_t slot) const {
    return dependents_[size_t(slot)];
  }
  // i+j+k of the face's lowest vertex.
  int32_t level(int32_t slot) const { return level_[size_t(slot)]; }
  // Every tracked slot in increasing level (by slot within a level), and where each level
  // starts in that list: the k-th lowest level is byLevel()[levelStarts()[k] ..
  // levelStarts()[k + 1]). A face's holders are one level below it.
  // Built on first use (not thread-safe: call them from one thread).
  const std::vector<int32_t>& byLevel() const {
    if (!level_order_built_) buildLevelOrder();
    return by_level_;
  }
  const std::vector<int32_t>& levelStarts() const {
    if (!level_order_built_) buildLevelOrder();
    return level_start_;
  }

  // The changing part of the state (presence, support, counters), without the grid's fixed
  // tables: about 2 B per slot instead of a full copy (~50 B per slot).
  struct Marks {
    DefaultInitVector<uint8_t> present, supported;
    int64_t num_unsupported = 0;
    int64_t evaluations = 0;
  };
  Marks marks() const { return Marks{present_, supported_, num_unsupported_, evaluations_}; }
  // Returns to a state taken by marks() of this object (same grid); clears the undo record.
  void restore(const Marks& m);

 private:
  enum : uint8_t { kUnused = 0, kInterior = 1, kBoundary = 2 };
  bool evalSupported(int32_t slot) const;
  void buildLevelOrder() const;
  // Propagates from the seeded worklist; stops early when `stop_on_new_unsupported` and a
  // face that is present turns unsupported. Returns false if stopped early.
  bool propagate(bool stop_on_new_unsupported);
  void pushDependents(int32_t slot);
  void setSupported(int32_t slot, bool value);
  void checkInterior(const std::vector<int32_t>& slots) const;
  void beginRecord();

  const CellGrid* grid_ = nullptr;
  std::shared_ptr<const CellGrid> grid_keep_;
  // Tables filled completely by the constructor (in parallel blocks; DefaultInitVector leaves
  // the memory untouched until then).
  DefaultInitVector<std::array<int32_t, 6>> nbr_;  // per cell: ids of c-e0, c+e0, c-e1, ... or -1
  DefaultInitVector<uint8_t> kind_;                // per slot
  DefaultInitVector<int32_t> level_;               // per slot: i+j+k of the face's lowest vertex
  // Per slot: holders of lower edge (v, e_b) [0, 1] and (v, e_c) [2, 3], b = a+1, c = a+2
  // (mod 3); -1 = a shell face (always present and supported).
  DefaultInitVector<std::array<int32_t, 4>> holders_;
  // Per slot: tracked faces this face holds (F_a(v + e_y), F_y(v + e_y), y != a), or -1.
  DefaultInitVector<std::array<int32_t, 4>> dependents_;
  mutable std::vector<int32_t> by_level_, level_start_;  // byLevel(), levelStarts()
  mutable bool level_order_built_ = false;
  DefaultInitVector<uint8_t> present_;    // per slot (1 for boundary, 0 for unused slots)
  DefaultInitVector<uint8_t> supported_;  // per slot (1 for unused slots)
  DefaultInitVector<uint8_t> ok_;         // per slot: present_ && supported_ (what holders need)
  int64_t num_unsupported_ = 0;
  int64_t evaluations_ = 0;

  struct Change {
    int32_t slot;
    uint8_t present, supported;  // old values
  };
  std::vector<Change> log_;                        // undo record of the last call
  int64_t log_unsupported_ = 0;                    // num_unsupported_ before it
  std::vector<std::pair<int32_t, int32_t>> heap_;  // (level, slot) min-heap
  DefaultInitVector<uint32_t> queued_;             // per slot: stamp when queued
  uint32_t stamp_ = 0;
};

}  // namespace sfcarve
