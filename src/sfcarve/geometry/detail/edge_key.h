// The key of a directed edge (a, b) of an indexed triangle list: a in the high 32 bits, so keys
// sort by a, then b. Shared by the mesh clean-up files (mesh_faces.cc, mesh_simplify.cc).
#pragma once
#include <cstdint>

namespace sfcarve {

inline uint64_t edgeKey(int32_t a, int32_t b) {
  return (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
}

}  // namespace sfcarve
