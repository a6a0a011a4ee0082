// Mesh reading through assimp (with our own validation around it) and deterministic writers.
#include "sfcarve/io/mesh_io.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

#include "sfcarve/core/atomic_file.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/isolate.h"
#include "sfcarve/io/mesh_readers.h"
#include "sfcarve/io/threemf.h"

namespace sfcarve {
namespace fs = std::filesystem;
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Collapses a (possibly multi-line) message to one line.
std::string oneLine(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

[[noreturn]] void badInput(const std::string& path, const std::string& problem) {
  throwError(ErrorCode::kBadInput, "cannot read mesh '" + path + "': " + oneLine(problem));
}

std::string readAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) badInput(path, "file cannot be opened");
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// Splits a line at whitespace, dropping a trailing '#' comment.
std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream ss(line.substr(0, line.find('#')));
  std::string t;
  while (ss >> t) out.push_back(t);
  return out;
}

bool isNumber(const std::string& t) {
  if (t.empty()) return false;
  char* end = nullptr;
  std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size();
}

bool isIndex(const std::string& t, long long* value) {
  if (t.empty()) return false;
  char* end = nullptr;
  *value = std::strtoll(t.c_str(), &end, 10);
  return end == t.c_str() + t.size();
}

// assimp's OBJ parser silently reads non-numeric coordinates ("1,5", "abc") as something;
// check the vertex lines ourselves. Faces are range-checked by assimp.
void prescanObj(const std::string& path, const std::string& text) {
  std::istringstream in(text);
  std::string line;
  for (size_t lineno = 1; std::getline(in, line); ++lineno) {
    const size_t at = line.find_first_not_of(" \t");
    if (at == std::string::npos || line[at] != 'v' || at + 1 >= line.size() ||
        (line[at + 1] != ' ' && line[at + 1] != '\t')) {
      continue;  // only vertex positions are checked
    }
    const auto tok = tokens(line);
    if (tok.empty() || tok[0] != "v") continue;
    if (tok.size() < 4) {
      badInput(path, "malformed OBJ: vertex with fewer than 3 coordinates on line " +
                         std::to_string(lineno));
    }
    for (size_t i = 1; i < tok.size(); ++i) {
      if (!isNumber(tok[i])) {
        badInput(path, "malformed OBJ: non-numeric vertex coordinate '" + tok[i] + "' on line " +
                           std::to_string(lineno));
      }
    }
  }
}

// assimp's OFF importer clamps out-of-range face indices with only a log message; check the
// header counts and the indices ourselves (ASCII OFF only).
void prescanOff(const std::string& path, const std::string& text) {
  std::istringstream in(text);
  std::string line;
  size_t lineno = 0;
  auto next = [&](std::vector<std::string>* tok) {
    while (std::getline(in, line)) {
      ++lineno;
      *tok = tokens(line);
      if (!tok->empty()) return true;
    }
    return false;
  };
  std::vector<std::string> tok;
  if (!next(&tok)) badInput(path, "malformed OFF: no header");
  size_t first = 0;
  const std::string head = lower(tok[0]);
  if (head.size() >= 3 && head.compare(head.size() - 3, 3, "off") == 0) {
    if (tok.size() > 1 && lower(tok[1]) == "binary") return;  // binary OFF: leave to assimp
    first = 1;
  }
  if (tok.size() <= first) {  // the counts are on the next line
    if (!next(&tok)) badInput(path, "malformed OFF: no element counts");
    first = 0;
  }
  long long nv = 0, nf = 0;
  if (tok.size() < first + 2 || !isIndex(tok[first], &nv) || !isIndex(tok[first + 1], &nf) ||
      nv < 0 || nf < 0) {
    badInput(path, "malformed OFF: bad element counts on line " + std::to_string(lineno));
  }
  for (long long i = 0; i < nv; ++i) {
    if (!next(&tok)) badInput(path, "malformed OFF: file ends inside the vertex list");
    if (tok.size() < 3 || !isNumber(tok[0]) || !isNumber(tok[1]) || !isNumber(tok[2])) {
      badInput(path, "malformed OFF: bad vertex on line " + std::to_string(lineno));
    }
  }
  for (long long i = 0; i < nf; ++i) {
    if (!next(&tok)) badInput(path, "malformed OFF: file ends inside the face list");
    long long n = 0;
    if (!isIndex(tok[0], &n) || n < 1 || tok.size() < static_cast<size_t>(n) + 1) {
      badInput(path, "malformed OFF: bad face on line " + std::to_string(lineno));
    }
    for (long long k = 1; k <= n; ++k) {
      long long idx = 0;
      if (!isIndex(tok[k], &idx) || idx < 0 || idx >= nv) {
        badInput(path, "malformed OFF: face references vertex " + tok[k] + " of " +
                           std::to_string(nv) + " on line " + std::to_string(lineno));
      }
    }
  }
}

// Rotation taking the given input axis onto +z (a proper rotation, det +1).
Eigen::Matrix3d upRotation(const std::string& up) {
  Eigen::Matrix3d r;
  if (up == "z") {
    r.setIdentity();
  } else if (up == "-z") {  // 180 deg about x
    r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  } else if (up == "y") {  // +90 deg about x: (x, y, z) -> (x, -z, y)
    r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  } else if (up == "-y") {  // -90 deg about x: (x, y, z) -> (x, z, -y)
    r << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  } else if (up == "x") {  // -90 deg about y: (x, y, z) -> (-z, y, x)
    r << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  } else {  // "-x": +90 deg about y: (x, y, z) -> (z, y, -x)
    r << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  }
  return r;
}

double unitScale(const std::string& units) {
  if (units == "cm") return 10.0;
  if (units == "m") return 1000.0;
  if (units == "in") return 25.4;
  return 1.0;
}

Eigen::Matrix4d toEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d e;
  e << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return e;
}

// Appends every mesh instance of the node tree, with its accumulated node transform.
void collect(const std::string& path, const aiScene* scene, const aiNode* node,
             const Eigen::Matrix4d& parent, std::vector<char>* used, TriMesh* out) {
  const Eigen::Matrix4d xf = parent * toEigen(node->mTransformation);
  for (unsigned i = 0; i < node->mNumMeshes; ++i) {
    const unsigned mi = node->mMeshes[i];
    if (mi >= scene->mNumMeshes) badInput(path, "malformed content: bad mesh reference");
    (*used)[mi] = 1;
    const aiMesh* mesh = scene->mMeshes[mi];
    const int32_t base = static_cast<int32_t>(out->vertices.size());
    out->vertices.reserve(out->vertices.size() + mesh->mNumVertices);
    out->triangles.reserve(out->triangles.size() + mesh->mNumFaces);
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        badInput(path, "vertex " + std::to_string(v) + " has a NaN or infinite coordinate");
      }
      const Eigen::Vector4d q = xf * Eigen::Vector4d(p.x, p.y, p.z, 1.0);
      out->vertices.emplace_back(q.x(), q.y(), q.z());
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no volume
      std::array<int32_t, 3> t;
      for (int k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= mesh->mNumVertices) {
          badInput(path, "malformed content: face references vertex " +
                             std::to_string(face.mIndices[k] + 1) + " of " +
                             std::to_string(mesh->mNumVertices));
        }
        t[k] = base + static_cast<int32_t>(face.mIndices[k]);
      }
      out->triangles.push_back(t);
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) {
    collect(path, scene, node->mChildren[c], xf, used, out);
  }
}

double totalVolume(const MeshTopology& t) {
  double v = 0.0;
  for (const auto& s : t.shells) v += s.signed_volume_mm3;
  return v;
}

// ---- writers -----------------------------------------------------------------------------

void put32(std::string* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void putFloat(std::string* out, double x) {
  const float f = static_cast<float>(x);
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  put32(out, u);
}

void checkIndices(const TriMesh& mesh) {
  const int32_t nv = static_cast<int32_t>(mesh.vertices.size());
  for (const auto& t : mesh.triangles) {
    for (int32_t i : t) {
      if (i < 0 || i >= nv)
        throwError(ErrorCode::kInternal, "writeMesh: triangle index out of range");
    }
  }
}

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throwError(ErrorCode::kIo, "cannot write output '" + path + "'");
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  f.close();
  if (!f) throwError(ErrorCode::kIo, "cannot write output '" + path + "': write failed");
}

std::string stlBytes(const TriMesh& mesh) {
  std::string out;
  out.reserve(84 + 50 * mesh.triangles.size());
  std::string header = "sfcarve binary STL, units mm";
  header.resize(80, ' ');
  out += header;
  put32(&out, static_cast<uint32_t>(mesh.triangles.size()));
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const Eigen::Vector3d& b = mesh.vertices[t[1]];
    const Eigen::Vector3d& c = mesh.vertices[t[2]];
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    const double len = cr.norm();
    const Eigen::Vector3d n = len > 0.0 ? Eigen::Vector3d(cr / len) : Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d* p : {&n, &a, &b, &c}) {
      putFloat(&out, p->x());
      putFloat(&out, p->y());
      putFloat(&out, p->z());
    }
    out.push_back(0);
    out.push_back(0);
  }
  return out;
}

std::string objBytes(const TriMesh& mesh) {
  std::string out = "# sfcarve OBJ, units mm, " + std::to_string(mesh.vertices.size()) +
                    " vertices, " + std::to_string(mesh.triangles.size()) + " triangles\n";
  out.reserve(out.size() + 40 * mesh.vertices.size() + 24 * mesh.triangles.size());
  char buf[128];
  for (const auto& v : mesh.vertices) {
    out += "v " + formatMeshCoordinate(v.x()) + " " + formatMeshCoordinate(v.y()) + " " +
           formatMeshCoordinate(v.z()) + "\n";
  }
  for (const auto& t : mesh.triangles) {
    const int n = std::snprintf(buf, sizeof buf, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
    out.append(buf, static_cast<size_t>(n));
  }
  return out;
}

}  // namespace

bool MeshReadOptions::IsValid(std::string* error) const {
  static const char* const kUps[] = {"x", "y", "z", "-x", "-y", "-z"};
  static const char* const kUnits[] = {"mm", "cm", "m", "in"};
  auto fail = [&](const std::string& msg) {
    if (error) *error = msg;
    return false;
  };
  if (std::find(std::begin(kUps), std::end(kUps), up) == std::end(kUps)) {
    return fail("up must be one of x|y|z|-x|-y|-z, got '" + up + "'");
  }
  if (std::find(std::begin(kUnits), std::end(kUnits), units) == std::end(kUnits)) {
    return fail("units must be one of mm|cm|m|in, got '" + units + "'");
  }
  if (!std::isfinite(scale) || scale <= 0.0) {
    return fail("scale must be a positive finite number, got " + std::to_string(scale));
  }
  return true;
}

MeshReadResult readMesh(const std::string& path, const MeshReadOptions& options,
                        const RunContext& run) {
  std::string why;
  if (!options.IsValid(&why)) throwError(ErrorCode::kBadOptions, "mesh read options: " + why);

  std::error_code ec;
  if (!fs::exists(path, ec)) badInput(path, "file does not exist");
  if (!fs::is_regular_file(path, ec)) badInput(path, "not a regular file");
  if (fs::file_size(path, ec) == 0 || ec) badInput(path, "file is empty");

  const std::string ext = lower(fs::path(path).extension().string());
  static const char* const kExts[] = {".obj", ".stl", ".ply", ".off", ".3mf"};
  if (std::find(std::begin(kExts), std::end(kExts), ext) == std::end(kExts)) {
    badInput(path, "unsupported format '" + (ext.empty() ? std::string("(no extension)") : ext) +
                       "' (supported: .obj .stl .ply .off .3mf)");
  }
  if (ext == ".3mf") {
    // A 3MF package is a zip archive; assimp's 3MF importer leaks when handed anything else.
    char magic[4] = {0, 0, 0, 0};
    std::ifstream f(path, std::ios::binary);
    f.read(magic, 4);
    if (!f || std::memcmp(magic, "PK\x03\x04", 4) != 0) {
      badInput(path, "malformed 3MF: not a zip package");
    }
  }
  if (ext == ".obj" || ext == ".off") {
    const std::string text = readAll(path);
    if (ext == ".obj") {
      prescanObj(path, text);
    } else {
      prescanOff(path, text);
    }
  }

  TriMesh soup;
  if (!readStrictFormat(path, ext, &soup)) {  // STL and PLY: our own strict readers
    if (ext == ".3mf")  // assimp's zip reader asserts on e.g. a bad CRC: probe in a child first
      probeInChildProcess(path, "the 3MF package", [&] { Assimp::Importer().ReadFile(path, 0); },
                          120, run);
    Assimp::Importer importer;
    const aiScene* scene =
        importer.ReadFile(path, aiProcess_Triangulate | aiProcess_ValidateDataStructure);
    if (!scene) {
      const std::string err = importer.GetErrorString();
      if (err.find("mNumMeshes is 0") != std::string::npos) badInput(path, "contains no mesh");
      badInput(path, "malformed content (assimp: " + oneLine(importer.GetErrorString()) + ")");
    }
    if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) badInput(path, "malformed content (incomplete)");
    std::vector<char> used(scene->mNumMeshes, 0);
    if (scene->mRootNode)
      collect(path, scene, scene->mRootNode, Eigen::Matrix4d::Identity(), &used, &soup);
    for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
      // Meshes not referenced by a node (should not happen) are taken as they are.
      if (used[i]) continue;
      aiNode node;
      node.mNumMeshes = 1;
      node.mMeshes = new unsigned[1]{i};  // freed by ~aiNode
      collect(path, scene, &node, Eigen::Matrix4d::Identity(), &used, &soup);
    }
  }
  if (soup.triangles.empty()) badInput(path, "contains no triangles");

  // World mm, +z up: units, scale, then the up rotation.
  const double s = unitScale(options.units) * options.scale;
  const Eigen::Matrix3d rot = s * upRotation(options.up);
  for (auto& v : soup.vertices) {
    v = rot * v;
    if (!v.allFinite()) badInput(path, "coordinates overflow after scaling");
  }

  MeshReadResult result;
  result.mesh = weldVertices(soup);
  if (result.mesh.triangles.empty()) badInput(path, "contains only degenerate triangles");
  result.topology = analyzeTopology(result.mesh);

  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  result.mesh.bounds(&lo, &hi);
  const double diag = (hi - lo).norm();
  double volume = totalVolume(result.topology);
  if (!(std::abs(volume) > 1e-6 * diag * diag * diag)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "mesh has zero volume (%.3g mm^3 for a %.3g mm bounding box)",
                  volume, diag);
    badInput(path, buf);
  }
  if (volume < 0.0) {
    for (auto& t : result.mesh.triangles) std::swap(t[1], t[2]);
    result.topology = analyzeTopology(result.mesh);
    result.warnings.push_back("mesh is inside out (negative volume): all triangles were flipped");
  }
  const MeshTopology& t = result.topology;
  if (t.boundary_edges > 0) {
    result.warnings.push_back("mesh is not closed (" + std::to_string(t.boundary_edges) +
                              " boundary edges)");
  }
  if (t.nonmanifold_edges > 0) {
    result.warnings.push_back("mesh has " + std::to_string(t.nonmanifold_edges) +
                              " non-manifold edges");
  }
  if (t.misoriented_edges > 0) {
    result.warnings.push_back("mesh is not consistently oriented (" +
                              std::to_string(t.misoriented_edges) +
                              " misoriented edges)");
  }
  if (t.degenerate_triangles > 0) {
    result.warnings.push_back("mesh has " + std::to_string(t.degenerate_triangles) +
                              " zero-area triangles");
  }
  return result;
}

Eigen::Matrix3d readTransform(const MeshReadOptions& options) {
  return unitScale(options.units) * options.scale * upRotation(options.up);
}

MeshFormat parseMeshFormat(const std::string& name) {
  std::string n = lower(name);
  if (!n.empty() && n[0] == '.') n.erase(0, 1);
  if (n == "stl") return MeshFormat::kStl;
  if (n == "obj") return MeshFormat::kObj;
  if (n == "3mf") return MeshFormat::k3mf;
  throwError(ErrorCode::kBadOptions, "unknown mesh format '" + name + "' (stl|obj|3mf)");
}

const char* extensionOf(MeshFormat f) {
  switch (f) {
    case MeshFormat::kStl:
      return ".stl";
    case MeshFormat::kObj:
      return ".obj";
    case MeshFormat::k3mf:
      return ".3mf";
  }
  return ".stl";
}

void writeMesh(const std::string& path, const TriMesh& mesh, MeshFormat format,
               const PrintSettings& print, const RunContext& run) {
  checkIndices(mesh);
  writeAtomically(path, [&](const std::string& tmp) {
    switch (format) {
      case MeshFormat::kStl:
        writeBytes(tmp, stlBytes(mesh));
        break;
      case MeshFormat::kObj:
        writeBytes(tmp, objBytes(mesh));
        break;
      case MeshFormat::k3mf:
        writeBytes(tmp, threeMfBytes(mesh, print));
        break;
    }
  }, run);
}

std::string formatMeshCoordinate(double v) {
  char buf[40];
  // Below 1e4 mm: 9 significant digits (< 1e-5 mm rounding), as always; beyond, every double
  // exactly, so a model far from the origin keeps its shape.
  std::snprintf(buf, sizeof buf, std::abs(v) < 1e4 ? "%.9g" : "%.17g", v);
  return buf;
}

double meshCoordinateRoundingMm(MeshFormat format, double abs_mm) {
  const double a = std::abs(abs_mm);
  if (!std::isfinite(a)) return std::numeric_limits<double>::infinity();
  if (format == MeshFormat::kStl) {
    const float f = static_cast<float>(a);
    if (!std::isfinite(f)) return std::numeric_limits<double>::infinity();
    return 0.5 * (double(std::nextafter(f, std::numeric_limits<float>::infinity())) - double(f));
  }
  if (a < 1e4) return a > 0 ? 0.5 * std::pow(10.0, std::floor(std::log10(a)) - 8) : 0.0;
  return 0.5 * (std::nextafter(a, std::numeric_limits<double>::infinity()) - a);
}

}  // namespace sfcarve
