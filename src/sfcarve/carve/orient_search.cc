#include "sfcarve/carve/orient_search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>

#include "sfcarve/carve/base_cut_search.h"
#include "sfcarve/core/error.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/model/orient.h"

namespace sfcarve {

bool OrientSearchOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(max_tilt_deg >= 0 && max_tilt_deg < 90))
    return fail("OrientSearchOptions::max_tilt_deg must be in [0, 90) degrees");
  if (max_idealized < 1) return fail("the orientation search needs at least one idealized solve");
  if (max_carves < 1) return fail("the orientation search needs at least one full carve");
  return true;
}

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kMinus = -std::numeric_limits<double>::infinity();

// Margin of the uncarved model (cut at depth_mm first when > 0), with the carve's contact rule;
// -infinity when the cut removes it.
double solidMargin(const TriMesh& mesh, double depth_mm, const ContactOptions& contact) {
  try {
    if (depth_mm > 0) return solidMarginAfterCut(mesh, depth_mm, contact);
  } catch (const Error& e) {
    if (e.code() != ErrorCode::kNothingToCarve) throw;
    return kMinus;
  }
  const ContactRegion cr = contactRegion(mesh, contact);
  return signedMargin(cr.hull, meshMoments(mesh).centreOfMass().head<2>());
}

void say(const RunContext& run, const char* kind, double tilt, double margin) {
  if (!run.reportsProgress()) return;
  char b[128];
  std::snprintf(b, sizeof b, "orient tilt %.3f deg: %s margin %.3f mm", tilt, kind, margin);
  run.progress(b);
}

PrepareOptions inPose(PrepareOptions po, const OrientCandidate& c) {
  po.orient.mode = OrientMode::kRotation;
  po.orient.rotation = c.rotation;
  return po;
}

}  // namespace

OrientSearchResult searchOrientation(const std::string& path, const PrepareOptions& po,
                                     const CarveOptions& co, const OrientSearchOptions& o,
                                     PrepareResult* model, CarveResult* result,
                                     const RunContext& run) {
  const auto t0 = Clock::now();
  std::string err;
  if (!o.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  const auto* stand = dynamic_cast<const StandGoal*>(co.goal.get());
  if (!stand) throwError(ErrorCode::kBadOptions, "the orientation search is for the stand goal");
  const double need = stand->options().min_margin_mm;
  OrientSearchResult r;
  // The repaired surface as given (no pose, no cut): the hull and every solid margin.
  PrepareOptions p0 = po;
  p0.orient = OrientOptions();
  p0.base_cut.depth_mm = 0;
  const PrepareResult surface = prepareSurface(path, p0, run);
  const ConvexHull hull = convexHullOf(surface.outer);
  r.hull_faces = hull.faces.size();
  auto& cands = r.candidates;
  cands.emplace_back();  // the given orientation
  std::vector<int> faces;
  for (size_t f = 0; f < hull.faces.size(); ++f)
    if (hull.faces[f].tilt_deg <= o.max_tilt_deg && hull.faces[f].tilt_deg > 1e-6)
      faces.push_back(int(f));
  std::stable_sort(faces.begin(), faces.end(), [&](int a, int b) {
    return hull.faces[size_t(a)].tilt_deg < hull.faces[size_t(b)].tilt_deg;
  });
  for (int f : faces) {
    OrientCandidate c;
    c.face = f;
    c.normal = hull.faces[size_t(f)].normal;
    c.face_area_mm2 = hull.faces[size_t(f)].area_mm2;
    c.rotation = rotationOntoGround(c.normal);
    cands.push_back(c);
  }
  {
    // The face the given orientation stands on: the hull face facing most nearly down.
    size_t down = 0;
    for (size_t f = 1; f < hull.faces.size(); ++f)
      if (hull.faces[f].normal.z() < hull.faces[down].normal.z()) down = f;
    cands[0].normal = hull.faces[down].normal;
    cands[0].face_area_mm2 = hull.faces[down].area_mm2;
  }
  // 1. Solid margins (cheap): every candidate.
  for (auto& c : cands) {
    run.throwIfCancelled();
    rotationAxisAngle(c.rotation, &c.axis, &c.tilt_deg);
    c.solid_margin_mm =
        solidMargin(c.face < 0 ? surface.outer : rotatedMesh(surface.outer, c.rotation),
                    po.base_cut.depth_mm, co.contactOptions());
  }
  // 2. Idealized margins: the given pose, then the best solid margins (ties: the smaller tilt),
  // the latter only when the given pose does not reach with its carve (step 3).
  std::vector<size_t> order(cands.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin() + 1, order.end(), [&](size_t a, size_t b) {
    return cands[a].solid_margin_mm > cands[b].solid_margin_mm;
  });
  const auto solveAt = [&](size_t i) {
    OrientCandidate& c = cands[i];
    c.idealized_margin_mm = idealizedMargin(path, inPose(po, c), co, run);
    say(run, "idealized", c.tilt_deg, *c.idealized_margin_mm);
  };
  // 3. Full carves, by tilt, of the promising candidates.
  bool have = false;  // *model / *result hold a carve
  int carves = 0;
  const auto carveAt = [&](size_t i) {
    OrientCandidate& c = cands[i];
    PrepareResult m;
    CarveResult cr;
    try {
      m = prepare(path, inPose(po, c), run);
      cr = carve(m, co, run);
    } catch (const Error& e) {
      if (e.code() != ErrorCode::kNothingToCarve) throw;
      return;  // not carved
    }
    ++carves;
    c.carved_margin_mm = cr.margin_mm;
    c.reaches = cr.goal_reached;
    say(run, "carved", c.tilt_deg, cr.margin_mm);
    const bool first_reach = cr.goal_reached && !(r.chosen >= 0 && cands[size_t(r.chosen)].reaches);
    const bool better = r.chosen < 0 || (!cands[size_t(r.chosen)].reaches &&
                                         cr.margin_mm > *cands[size_t(r.chosen)].carved_margin_mm);
    if (first_reach || better) {
      r.chosen = int(i);
      *model = std::move(m);
      *result = std::move(cr);
      have = true;
    }
  };
  const auto reached = [&] { return r.chosen >= 0 && cands[size_t(r.chosen)].reaches; };
  const auto promising = [&](const OrientCandidate& c) {
    return (c.idealized_margin_mm && *c.idealized_margin_mm >= need) || c.solid_margin_mm >= need;
  };
  // The given orientation first: a model that stands as given is not tilted.
  solveAt(0);
  if (promising(cands[0])) carveAt(0);
  carves = 0;  // max_carves counts the tilted poses
  if (!reached())
    for (size_t k = 1; k < order.size() && k < size_t(o.max_idealized); ++k) solveAt(order[k]);
  for (size_t i = 1; i < cands.size() && carves < o.max_carves && !reached(); ++i) {
    if (promising(cands[i])) carveAt(i);
  }
  if (!reached())
    for (size_t i = 0; i < cands.size(); ++i)
      if (cands[i].solid_margin_mm >= need && !cands[i].carved_margin_mm) {
        carveAt(i);  // it stands uncarved, so carved too
        break;
      }
  if (!have) {
    // Nothing promising: the best idealized margin (the given orientation on ties).
    size_t best = 0;
    for (size_t i = 1; i < cands.size(); ++i)
      if (cands[i].idealized_margin_mm &&
          *cands[i].idealized_margin_mm > cands[best].idealized_margin_mm.value_or(kMinus))
        best = i;
    carveAt(best);
    if (!have) {
      // Nothing to carve in that pose: the given orientation, whose error is the user's.
      *model = prepare(path, inPose(po, cands[0]), run);
      *result = carve(*model, co, run);
      cands[0].carved_margin_mm = result->margin_mm;
      cands[0].reaches = result->goal_reached;
      r.chosen = 0;
    }
  }
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

OrientSearchResult searchOrientationThenBaseCut(
    const std::string& path, const PrepareOptions& po, const CarveOptions& co,
    const OrientSearchOptions& o, const BaseCutSearchOptions& bs, PrepareResult* model,
    CarveResult* result, std::optional<BaseCutSearchResult>* cut, const RunContext& run) {
  PrepareOptions uncut = po;
  uncut.base_cut.depth_mm = 0;
  OrientSearchResult r = searchOrientation(path, uncut, co, o, model, result, run);
  cut->reset();
  if (result->goal_reached) return r;
  const auto t0 = Clock::now();
  const int tilted = r.chosen;
  *cut = searchBaseCut(path, inPose(uncut, r.candidates[0]), co, bs, model, result, run);
  r.chosen = 0;
  if (!result->goal_reached && tilted > 0) {
    PrepareResult m;
    CarveResult c;
    BaseCutSearchResult s =
        searchBaseCut(path, inPose(uncut, r.candidates[size_t(tilted)]), co, bs, &m, &c, run);
    if (c.goal_reached || c.margin_mm > result->margin_mm) {
      *model = std::move(m);
      *result = std::move(c);
      *cut = std::move(s);
      r.chosen = tilted;
    }
  }
  r.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

std::string orientSearchJson(const OrientSearchResult& r, const OrientSearchOptions& o) {
  using J = nlohmann::ordered_json;
  auto vec = [](const Eigen::Vector3d& v) { return J::array({v.x(), v.y(), v.z()}); };
  auto opt = [](const std::optional<double>& v) { return v ? J(*v) : J(nullptr); };
  auto num = [](double v) { return std::isfinite(v) ? J(v) : J(nullptr); };
  J j;
  j["max_tilt_deg"] = o.max_tilt_deg;
  j["hull_faces"] = r.hull_faces;
  j["chosen"] = r.chosen;
  J cs = J::array();
  for (const auto& c : r.candidates)
    cs.push_back(
        {{"given", c.face < 0},
         {"tilt_deg", c.tilt_deg},
         {"axis", vec(c.axis)},
         {"face_normal_input_frame", vec(c.normal)},
         {"face_area_mm2", c.face_area_mm2},
         {"solid_margin_mm", num(c.solid_margin_mm)},
         {"idealized_margin_mm", c.idealized_margin_mm ? num(*c.idealized_margin_mm) : J(nullptr)},
         {"carved_margin_mm", opt(c.carved_margin_mm)},
         {"reaches", c.reaches}});
  j["candidates"] = cs;
  return j.dump();
}

}  // namespace sfcarve
