// Text functions of the verify report (verify.h): VerifyReport::toJson and ::summary are defined
// in verify_report.cc; these are shared with verifyMesh for its failure lines.
#pragma once
#include <string>

#include "sfcarve/core/format_text.h"
#include "sfcarve/check/verify.h"

namespace sfcarve {

// The failure line of one defect kind, e.g.
// "islands over voids: 2 regions in 1 layers (0.5 mm^2), worst layer 7 at z 1.500 mm, xy
// (3.00, 4.00)"; the worst-layer part only when s.worst is not empty.
std::string defectFailure(const char* name, const DefectStats& s);

}  // namespace sfcarve
