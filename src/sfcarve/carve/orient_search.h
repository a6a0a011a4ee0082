// --orient search (docs/method.md section 3.3): the pose, among the given one and the convex
// hull's faces within a tilt of the given down direction (-z), in which the stand goal is
// reached with the smallest tilt.
//
// Three figures of a pose, from cheap to costly, as in the base-cut search
// (base_cut_search.h): the solid margin (the uncarved model turned, clip and contact only),
// the idealized margin (prepare in the pose + one continuous solve) and the carved margin (the
// full carve). Every candidate gets the first; the given orientation and the best candidates
// by solid margin the second; the promising ones, by tilt, the third.
//
// A fixed base cut (PrepareOptions::base_cut) is made in every pose, after the rotation.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "sfcarve/carve/base_cut_search.h"
#include "sfcarve/carve/carve.h"
#include "sfcarve/model/prepare.h"

namespace sfcarve {

struct OrientSearchOptions {
  double max_tilt_deg = 15.0;  // --max-tilt: hull faces within this of -z, degrees, [0, 90)
  int max_idealized = 6;       // idealized solves at most (the given pose is one), >= 1
  int max_carves = 2;          // full carves of tilted poses at most (searchOrientation), >= 1
  bool IsValid(std::string* error) const;
};

struct OrientCandidate {
  int face = -1;  // index of the hull face (ConvexHull::faces); -1: the given orientation
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // settled = rotation * model
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         // of `rotation`
  double tilt_deg = 0.0;                                   // its angle
  Eigen::Vector3d normal = -Eigen::Vector3d::UnitZ();      // the face's outward normal, model frame
  double face_area_mm2 = 0.0;
  double solid_margin_mm = 0.0;               // the uncarved model in this pose, mm
  std::optional<double> idealized_margin_mm;  // when solved
  std::optional<double> carved_margin_mm;     // when carved
  bool reaches = false;                       // carved, and the goal is reached
};

struct OrientSearchResult {
  std::vector<OrientCandidate> candidates;  // by tilt (the given orientation first)
  int chosen = -1;                          // index into candidates
  size_t hull_faces = 0;
  double seconds = 0.0;
};

// The search: prepareSurface() once (no rotation, no cut) for the hull and the solid margins
// of every candidate. The given pose is solved, and carved when its idealized (or solid)
// margin reaches StandGoal::min_margin_mm; when that carve reaches, the search ends there.
// Otherwise the candidates with the best solid margins are solved (max_idealized solves in
// all), and the promising ones (idealized or solid margin reaching) are carved by tilt, at
// most max_carves, stopping at the first that reaches; when none does and a candidate stands
// uncarved, the one of least tilt of those is carved too (it stands). The result is the first carve
// that reaches (the smallest tilt among those carved), else the best carved margin; with nothing
// promising, the candidate of best idealized margin is carved. On return *model and *result hold
// the chosen carve (its PrepareResult::orient has mode kRotation). Stand goal only (Error
// kBadOptions otherwise).
OrientSearchResult searchOrientation(const std::string& path, const PrepareOptions& prepare_options,
                                     const CarveOptions& carve_options,
                                     const OrientSearchOptions& options, PrepareResult* model,
                                     CarveResult* result, const RunContext& run = RunContext());

// --orient search with --base-cut auto: searchOrientation() without a cut first (a tilt keeps
// the whole model); when no pose reaches, searchBaseCut() in the given pose (what
// --base-cut auto alone does, so adding the search never does worse), and when no cut reaches
// there either, in the pose searchOrientation() chose; the better carve is kept. The result's
// `chosen` is the pose of the kept carve; *cut the base-cut search that made it (empty when
// a pose reached uncut).
OrientSearchResult searchOrientationThenBaseCut(
    const std::string& path, const PrepareOptions& prepare_options,
    const CarveOptions& carve_options, const OrientSearchOptions& options,
    const BaseCutSearchOptions& cut_options, PrepareResult* model, CarveResult* result,
    std::optional<BaseCutSearchResult>* cut, const RunContext& run = RunContext());

// {"max_tilt_deg", "hull_faces", "chosen", "candidates": [{tilt_deg, axis, face_normal,
// face_area_mm2, solid_margin_mm, idealized_margin_mm, carved_margin_mm (null if not done),
// reaches}]}; positions in the model frame's axes (a rotation needs no origin).
std::string orientSearchJson(const OrientSearchResult& result, const OrientSearchOptions& options);

}  // namespace sfcarve
