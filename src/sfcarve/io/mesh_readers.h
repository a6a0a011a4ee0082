// Strict readers of our own for STL (ascii and binary) and PLY (ascii, binary little and big
// endian). Every count a file declares is checked against the bytes it holds before anything
// is allocated, every index against the vertex count, every number token for being a number:
// malformed input throws Error(kBadInput) with a one-line reason, never crashes or asserts.
// readMesh (mesh_io.h) uses them for .stl and .ply; the other formats go through assimp.
#pragma once
#include <string>

#include "sfcarve/core/mesh.h"

namespace sfcarve {

// Reads `path` as a triangle soup in FILE coordinates (no units, scale or up rotation), with
// coordinates rounded to float as the file stores them (or as assimp would). Polygons are
// fanned into triangles; points and lines are ignored. Returns false when the extension
// (".stl" / ".ply", lower case) is not one of ours, true when `soup` was filled.
// Throws Error(kBadInput) "cannot read mesh 'PATH': REASON" on malformed content, a NaN or
// infinite coordinate, a file that cannot be opened.
bool readStrictFormat(const std::string& path, const std::string& lower_ext, TriMesh* soup);

// The readers themselves, on the file's bytes (`path` only names the file in messages).
TriMesh parseStl(const std::string& path, const std::string& bytes);
TriMesh parsePly(const std::string& path, const std::string& bytes);

}  // namespace sfcarve
