#include "sfcarve/io/mesh_readers.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "sfcarve/core/error.h"

namespace sfcarve {
namespace {

// Vertex or triangle counts above this do not fit our int32 indices.
constexpr uint64_t kMaxElements = uint64_t(std::numeric_limits<int32_t>::max()) / 3;

[[noreturn]] void bad(const std::string& path, const std::string& problem) {
  std::string p = problem;
  for (char& c : p)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  throwError(ErrorCode::kBadInput, "cannot read mesh '" + path + "': " + p);
}

// Whitespace-separated tokens of a byte range; tracks the line for messages.
class Tokens {
 public:
  Tokens(const std::string& s, size_t begin) : s_(s), at_(begin) {}
  // Next token on any line; false at the end.
  bool next(std::string* t) {
    skipSpace(true);
    if (at_ >= s_.size()) return false;
    const size_t b = at_;
    while (at_ < s_.size() && !isSpace(s_[at_])) ++at_;
    t->assign(s_, b, at_ - b);
    return true;
  }
  // Skips the rest of the current line.
  void skipLine() {
    while (at_ < s_.size() && s_[at_] != '\n') ++at_;
  }
  size_t line() const { return line_; }
  size_t remaining() const { return s_.size() - std::min(at_, s_.size()); }

 private:
  static bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }
  void skipSpace(bool newlines) {
    while (at_ < s_.size() && isSpace(s_[at_]) && (newlines || s_[at_] != '\n')) {
      if (s_[at_] == '\n') ++line_;
      ++at_;
    }
  }
  const std::string& s_;
  size_t at_;
  size_t line_ = 1;
};

bool toDouble(const std::string& t, double* v) {
  if (t.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size();
}

// Coordinates are stored as float, as the file (binary) or assimp (text) would.
Eigen::Vector3d asFloat(const std::string& path, double x, double y, double z, size_t which) {
  const float f[3] = {float(x), float(y), float(z)};
  for (float c : f)
    if (!std::isfinite(c))
      bad(path, "vertex " + std::to_string(which) + " has a NaN or infinite coordinate");
  return {double(f[0]), double(f[1]), double(f[2])};
}

float getFloatLe(const char* p) {
  uint32_t u = uint32_t(uint8_t(p[0])) | uint32_t(uint8_t(p[1])) << 8 |
               uint32_t(uint8_t(p[2])) << 16 | uint32_t(uint8_t(p[3])) << 24;
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

// ---- STL ---------------------------------------------------------------------------------

TriMesh parseBinaryStl(const std::string& path, const std::string& b) {
  const uint64_t n = uint64_t(uint8_t(b[80])) | uint64_t(uint8_t(b[81])) << 8 |
                     uint64_t(uint8_t(b[82])) << 16 | uint64_t(uint8_t(b[83])) << 24;
  const uint64_t room = (b.size() - 84) / 50;
  if (n != room || 84 + 50 * n != b.size()) {
    bad(path, "malformed binary STL: the header declares " + std::to_string(n) +
                  " triangles but the file holds " + std::to_string(b.size()) + " bytes (" +
                  std::to_string(84 + 50 * n) + " expected)");
  }
  if (n > kMaxElements) bad(path, "binary STL has too many triangles");
  TriMesh m;
  m.vertices.reserve(3 * n);
  m.triangles.reserve(n);
  for (uint64_t f = 0; f < n; ++f) {
    const char* p = b.data() + 84 + 50 * f + 12;  // skip the normal
    const int32_t base = int32_t(m.vertices.size());
    for (int k = 0; k < 3; ++k) {
      m.vertices.push_back(asFloat(path, getFloatLe(p), getFloatLe(p + 4), getFloatLe(p + 8),
                                   m.vertices.size()));
      p += 12;
    }
    m.triangles.push_back({base, base + 1, base + 2});
  }
  return m;
}

TriMesh parseAsciiStl(const std::string& path, const std::string& b) {
  Tokens tk(b, 0);
  TriMesh m;
  std::string t;
  std::vector<Eigen::Vector3d> loop;
  enum { kOutside, kSolid, kFacet, kLoop } state = kOutside;
  auto expect = [&](const char* what) {
    if (!tk.next(&t) || t != what)
      bad(path, "malformed ASCII STL: expected '" + std::string(what) + "' on line " +
                    std::to_string(tk.line()));
  };
  bool any_solid = false;
  while (tk.next(&t)) {
    const std::string where = " on line " + std::to_string(tk.line());
    if (state == kOutside) {
      if (t != "solid") bad(path, "malformed ASCII STL: expected 'solid'" + where);
      tk.skipLine();  // the name
      state = kSolid;
      any_solid = true;
    } else if (state == kSolid) {
      if (t == "endsolid") {
        tk.skipLine();
        state = kOutside;
      } else if (t == "facet") {
        expect("normal");
        for (int k = 0; k < 3; ++k) {
          double v;
          if (!tk.next(&t) || !toDouble(t, &v))
            bad(path, "malformed ASCII STL: bad facet normal" + where);
        }
        expect("outer");
        expect("loop");
        loop.clear();
        state = kLoop;
      } else {
        bad(path, "malformed ASCII STL: unexpected '" + t.substr(0, 32) + "'" + where);
      }
    } else if (state == kLoop) {
      if (t == "vertex") {
        double x, y, z;
        std::string a, c, d;
        if (!tk.next(&a) || !tk.next(&c) || !tk.next(&d) || !toDouble(a, &x) ||
            !toDouble(c, &y) || !toDouble(d, &z))
          bad(path, "malformed ASCII STL: bad vertex" + where);
        if (m.vertices.size() + loop.size() >= kMaxElements) bad(path, "ASCII STL is too large");
        loop.push_back(asFloat(path, x, y, z, m.vertices.size() + loop.size()));
      } else if (t == "endloop") {
        const int32_t base = int32_t(m.vertices.size());
        m.vertices.insert(m.vertices.end(), loop.begin(), loop.end());
        for (size_t k = 2; k < loop.size(); ++k)
          m.triangles.push_back({base, base + int32_t(k - 1), base + int32_t(k)});
        state = kFacet;
      } else {
        bad(path, "malformed ASCII STL: unexpected '" + t.substr(0, 32) + "' in a facet" + where);
      }
    } else {  // kFacet: after endloop
      if (t != "endfacet") bad(path, "malformed ASCII STL: expected 'endfacet'" + where);
      state = kSolid;
    }
  }
  if (!any_solid) bad(path, "malformed ASCII STL: no 'solid'");
  if (state == kLoop || state == kFacet)
    bad(path, "malformed ASCII STL: the file ends inside a facet (truncated?)");
  // A missing final 'endsolid' is tolerated (state kSolid): many writers drop it.
  return m;
}

// ---- PLY ---------------------------------------------------------------------------------

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool plyType(const std::string& n, PlyType* t) {
  static const struct {
    const char* name;
    PlyType type;
  } kTypes[] = {{"char", PlyType::kInt8},     {"int8", PlyType::kInt8},
                {"uchar", PlyType::kUint8},   {"uint8", PlyType::kUint8},
                {"short", PlyType::kInt16},   {"int16", PlyType::kInt16},
                {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},
                {"int", PlyType::kInt32},     {"int32", PlyType::kInt32},
                {"uint", PlyType::kUint32},   {"uint32", PlyType::kUint32},
                {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32},
                {"double", PlyType::kFloat64}, {"float64", PlyType::kFloat64}};
  for (const auto& k : kTypes)
    if (n == k.name) {
      *t = k.type;
      return true;
    }
  return false;
}

size_t plySize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 1;
}

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
  PlyType type = PlyType::kFloat32;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> props;
};

// Reads PLY data values, ascii or binary, bounds-checked.
class PlyData {
 public:
  PlyData(const std::string& path, const std::string& b, size_t begin, int format)
      : path_(path), b_(b), at_(begin), format_(format), tk_(b, begin) {}
  double value(PlyType t) {
    if (format_ == 0) {
      std::string s;
      double v;
      if (!tk_.next(&s)) bad(path_, "malformed PLY: the file ends inside the data (truncated?)");
      if (!toDouble(s, &v)) bad(path_, "malformed PLY: non-numeric value '" + s.substr(0, 32) + "'");
      return v;
    }
    const size_t n = plySize(t);
    if (at_ + n > b_.size()) bad(path_, "malformed PLY: the file ends inside the data (truncated?)");
    unsigned char raw[8];
    for (size_t i = 0; i < n; ++i)
      raw[format_ == 1 ? i : n - 1 - i] = static_cast<unsigned char>(b_[at_ + i]);
    at_ += n;
    switch (t) {
      case PlyType::kInt8:
        return double(int8_t(raw[0]));
      case PlyType::kUint8:
        return double(raw[0]);
      case PlyType::kInt16: {
        int16_t v;
        std::memcpy(&v, raw, 2);
        return v;
      }
      case PlyType::kUint16: {
        uint16_t v;
        std::memcpy(&v, raw, 2);
        return v;
      }
      case PlyType::kInt32: {
        int32_t v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case PlyType::kUint32: {
        uint32_t v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case PlyType::kFloat32: {
        float v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case PlyType::kFloat64: {
        double v;
        std::memcpy(&v, raw, 8);
        return v;
      }
    }
    return 0;
  }
  // Bytes (binary) or characters (ascii) left: an upper bound on how many values can follow.
  size_t remaining() const { return format_ == 0 ? tk_.remaining() : b_.size() - at_; }

 private:
  const std::string& path_;
  const std::string& b_;
  size_t at_;
  int format_;  // 0 ascii, 1 little endian, 2 big endian
  Tokens tk_;
};

}  // namespace

TriMesh parseStl(const std::string& path, const std::string& b) {
  if (b.empty()) bad(path, "file is empty");
  // Binary when the size matches the declared count; ascii when it starts with "solid".
  const size_t first = b.find_first_not_of(" \t\r\n");
  const bool solid = first != std::string::npos && b.compare(first, 5, "solid") == 0;
  if (b.size() >= 84) {
    const uint64_t n = uint64_t(uint8_t(b[80])) | uint64_t(uint8_t(b[81])) << 8 |
                       uint64_t(uint8_t(b[82])) << 16 | uint64_t(uint8_t(b[83])) << 24;
    if (84 + 50 * n == b.size() || !solid) return parseBinaryStl(path, b);
  } else if (!solid) {
    bad(path, "malformed STL: " + std::to_string(b.size()) +
                  " bytes is too short for a binary STL and it does not start with 'solid'");
  }
  return parseAsciiStl(path, b);
}

TriMesh parsePly(const std::string& path, const std::string& b) {
  // Header: lines up to "end_header".
  size_t at = 0, lineno = 0;
  auto line = [&](std::vector<std::string>* tok) {
    if (at >= b.size()) bad(path, "malformed PLY: the header has no 'end_header' (truncated?)");
    size_t e = b.find('\n', at);
    if (e == std::string::npos) e = b.size();
    const std::string l = b.substr(at, e - at);
    at = e + 1;
    ++lineno;
    tok->clear();
    Tokens t(l, 0);
    std::string s;
    while (t.next(&s)) tok->push_back(s);
  };
  std::vector<std::string> tok;
  line(&tok);
  if (tok.size() != 1 || tok[0] != "ply") bad(path, "malformed PLY: the file does not start with 'ply'");
  int format = -1;
  std::vector<PlyElement> elems;
  for (;;) {
    if (lineno > 100000) bad(path, "malformed PLY: header too long");
    line(&tok);
    const std::string where = " on header line " + std::to_string(lineno);
    if (tok.empty()) continue;
    if (tok[0] == "end_header") break;
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "format") {
      if (tok.size() != 3) bad(path, "malformed PLY: bad format line" + where);
      if (tok[1] == "ascii") format = 0;
      else if (tok[1] == "binary_little_endian") format = 1;
      else if (tok[1] == "binary_big_endian") format = 2;
      else bad(path, "malformed PLY: unknown format '" + tok[1].substr(0, 32) + "'" + where);
    } else if (tok[0] == "element") {
      if (tok.size() != 3) bad(path, "malformed PLY: bad element line" + where);
      PlyElement e;
      e.name = tok[1];
      char* end = nullptr;
      const unsigned long long c = std::strtoull(tok[2].c_str(), &end, 10);
      if (tok[2].empty() || tok[2][0] == '-' || end != tok[2].c_str() + tok[2].size() ||
          c > kMaxElements)
        bad(path, "malformed PLY: bad element count '" + tok[2].substr(0, 32) + "'" + where);
      e.count = c;
      elems.push_back(e);
    } else if (tok[0] == "property") {
      if (elems.empty()) bad(path, "malformed PLY: property before any element" + where);
      PlyProperty p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.is_list = true;
        if (!plyType(tok[2], &p.count_type) || !plyType(tok[3], &p.type) ||
            p.count_type == PlyType::kFloat32 || p.count_type == PlyType::kFloat64)
          bad(path, "malformed PLY: bad list property types" + where);
        p.name = tok[4];
      } else if (tok.size() == 3) {
        if (!plyType(tok[1], &p.type)) bad(path, "malformed PLY: unknown property type '" + tok[1].substr(0, 32) + "'" + where);
        p.name = tok[2];
      } else {
        bad(path, "malformed PLY: bad property line" + where);
      }
      elems.back().props.push_back(p);
    } else {
      bad(path, "malformed PLY: unknown header keyword '" + tok[0].substr(0, 32) + "'" + where);
    }
  }
  if (format < 0) bad(path, "malformed PLY: no format line");
  PlyData data(path, b, at, format);
  TriMesh m;
  uint64_t nv = 0;
  bool have_vertices = false;
  for (const PlyElement& e : elems) {
    // Every element takes at least one byte (binary) or two characters (ascii) per property:
    // a count the file cannot hold is refused before anything is allocated.
    const size_t per = e.props.empty() ? 0 : (format == 0 ? 2 * e.props.size() : e.props.size());
    if (per > 0 && e.count > data.remaining() / per + 1)
      bad(path, "malformed PLY: element '" + e.name.substr(0, 32) + "' declares " +
                    std::to_string(e.count) + " entries but the file holds far fewer (truncated?)");
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    int ix = -1, iy = -1, iz = -1, iface = -1;
    for (size_t k = 0; k < e.props.size(); ++k) {
      const auto& p = e.props[k];
      if (is_vertex && !p.is_list) {
        if (p.name == "x") ix = int(k);
        if (p.name == "y") iy = int(k);
        if (p.name == "z") iz = int(k);
      }
      if (is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index"))
        iface = int(k);
    }
    if (is_vertex) {
      if (have_vertices) bad(path, "malformed PLY: two vertex elements");
      if (ix < 0 || iy < 0 || iz < 0) bad(path, "malformed PLY: the vertex element has no x, y, z");
      have_vertices = true;
      nv = e.count;
      m.vertices.reserve(e.count);
    }
    if (is_face && iface < 0) bad(path, "malformed PLY: the face element has no vertex_indices list");
    if (is_face && !have_vertices) bad(path, "malformed PLY: faces before vertices");
    std::vector<double> xyz(3);
    std::vector<int64_t> poly;
    for (uint64_t i = 0; i < e.count; ++i) {
      for (size_t k = 0; k < e.props.size(); ++k) {
        const auto& p = e.props[k];
        if (!p.is_list) {
          const double v = data.value(p.type);
          if (int(k) == ix) xyz[0] = v;
          if (int(k) == iy) xyz[1] = v;
          if (int(k) == iz) xyz[2] = v;
          continue;
        }
        const double cnt = data.value(p.count_type);
        if (!(cnt >= 0) || cnt != std::floor(cnt) || cnt > double(data.remaining()))
          bad(path, "malformed PLY: bad list length in element '" + e.name.substr(0, 32) + "' " +
                        std::to_string(i));
        const auto n = size_t(cnt);
        if (int(k) == iface) poly.clear();
        for (size_t j = 0; j < n; ++j) {
          const double v = data.value(p.type);
          if (int(k) != iface) continue;
          if (!(v >= 0) || v != std::floor(v) || v >= double(nv))
            bad(path, "malformed PLY: face " + std::to_string(i) + " references vertex " +
                          std::to_string(v) + " of " + std::to_string(nv));
          poly.push_back(int64_t(v));
        }
      }
      if (is_vertex) m.vertices.push_back(asFloat(path, xyz[0], xyz[1], xyz[2], i));
      if (is_face) {
        if (m.triangles.size() + poly.size() >= kMaxElements) bad(path, "PLY has too many faces");
        for (size_t j = 2; j < poly.size(); ++j)
          m.triangles.push_back({int32_t(poly[0]), int32_t(poly[j - 1]), int32_t(poly[j])});
      }
    }
  }
  return m;
}

bool readStrictFormat(const std::string& path, const std::string& ext, TriMesh* soup) {
  if (ext != ".stl" && ext != ".ply") return false;
  std::ifstream f(path, std::ios::binary);
  if (!f) bad(path, "file cannot be opened");
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  *soup = ext == ".stl" ? parseStl(path, bytes) : parsePly(path, bytes);
  return true;
}

}  // namespace sfcarve
