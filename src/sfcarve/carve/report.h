// The outputs of `sfcarve carve` (carve.h): the JSON report and the three files written
// together (printable mesh, .vdb of grids, report).
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "sfcarve/carve/carve.h"
#include "sfcarve/model/prepare.h"

namespace sfcarve {

// Output files of `sfcarve carve`.
struct CarveOutputs {
  std::string mesh_path, vdb_path, json_path;
};
// Writes DIR/NAME.{stl|obj|3mf}, DIR/NAME.vdb (grids shell, cells, voids) and DIR/NAME.json.
// All three are written to temporary names first (registered in `run`) and renamed only when
// all are complete, together, under run.lockTemporaries() and only when `run` is not
// cancelled. `report` is the JSON text (see carveReportJson).
CarveOutputs writeCarveOutputs(const std::string& dir, const std::string& name,
                               const PrepareResult& model, const CarveResult& result,
                               const std::string& mesh_format, const std::string& report_json,
                               const RunContext& run = RunContext());

// The report's "orient" object (orient.h): mode, the rotation (matrix rows, axis, angle), its
// pivot (the model frame's origin in the input frame), the resting face, the tips. Positions
// shifted by origin_mm (model frame -> input frame).
nlohmann::ordered_json orientJson(const OrientResult& orient, const Eigen::Vector3d& origin_mm);

// The JSON report (deterministic key order). `timings` false leaves out wall-clock fields
// (used by determinism tests).
std::string carveReportJson(const PrepareResult& model, const CarveOptions& options,
                            const CarveResult& result, const std::string& input_path,
                            bool timings = true);

}  // namespace sfcarve
