#include "sfcarve/io/mesh_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

// ---- input files written by the test itself ------------------------------------------------

// Box [lo, lo + size] with 8 corners, corner i = lo + size * (i&1, (i>>1)&1, (i>>2)&1).
struct Box {
  Eigen::Vector3d lo{0, 0, 0};
  Eigen::Vector3d size{10, 10, 10};
  Eigen::Vector3d corner(int i) const {
    return lo + Eigen::Vector3d(size.x() * (i & 1), size.y() * ((i >> 1) & 1),
                                size.z() * ((i >> 2) & 1));
  }
};
// Faces as quads, CCW seen from outside (outward normals).
const int kQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                          {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};

std::vector<std::array<int, 3>> boxTriangles() {
  std::vector<std::array<int, 3>> t;
  for (const auto& q : kQuads) {
    t.push_back({q[0], q[1], q[2]});
    t.push_back({q[0], q[2], q[3]});
  }
  return t;
}

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("sfcarve_mesh_io_test_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

std::string write(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

std::string readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

std::string objText(const Box& b, bool open = false) {
  std::ostringstream s;
  s << "# cube\n";
  for (int i = 0; i < 8; ++i) {
    const auto c = b.corner(i);
    s << "v " << c.x() << " " << c.y() << " " << c.z() << "\n";
  }
  for (int f = 0; f < (open ? 5 : 6); ++f) {
    s << "f " << kQuads[f][0] + 1 << " " << kQuads[f][1] + 1 << " " << kQuads[f][2] + 1 << " "
      << kQuads[f][3] + 1 << "\n";
  }
  return s.str();
}

std::string asciiStl(const Box& b) {
  std::ostringstream s;
  s << "solid cube\n";
  for (const auto& t : boxTriangles()) {
    s << " facet normal 0 0 0\n  outer loop\n";
    for (int k : t) {
      const auto c = b.corner(k);
      s << "   vertex " << c.x() << " " << c.y() << " " << c.z() << "\n";
    }
    s << "  endloop\n endfacet\n";
  }
  s << "endsolid cube\n";
  return s.str();
}

void pack32(std::string* s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void packFloat(std::string* s, float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  pack32(s, u);
}

std::string binaryStl(const Box& b) {
  std::string s(80, 'h');  // header must not matter (and does not start with "solid")
  const auto tris = boxTriangles();
  pack32(&s, static_cast<uint32_t>(tris.size()));
  for (const auto& t : tris) {
    for (int k = 0; k < 3; ++k) packFloat(&s, 0.0f);  // normal: readers recompute
    for (int k : t) {
      const auto c = b.corner(k);
      packFloat(&s, static_cast<float>(c.x()));
      packFloat(&s, static_cast<float>(c.y()));
      packFloat(&s, static_cast<float>(c.z()));
    }
    s.push_back(0);
    s.push_back(0);
  }
  return s;
}

std::string plyText(const Box& b) {
  std::ostringstream s;
  s << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
       "property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < 8; ++i) {
    const auto c = b.corner(i);
    s << c.x() << " " << c.y() << " " << c.z() << "\n";
  }
  for (const auto& q : kQuads)
    s << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << "\n";
  return s.str();
}

std::string offText(const Box& b) {
  std::ostringstream s;
  s << "OFF\n8 6 0\n";
  for (int i = 0; i < 8; ++i) {
    const auto c = b.corner(i);
    s << c.x() << " " << c.y() << " " << c.z() << "\n";
  }
  for (const auto& q : kQuads)
    s << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << "\n";
  return s.str();
}

// A 3MF package: an uncompressed ("stored") zip with the three required parts.
uint32_t crc32(const std::string& d) {
  uint32_t c = 0xFFFFFFFFu;
  for (unsigned char ch : d) {
    c ^= ch;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}
void pack16(std::string* s, uint16_t v) {
  s->push_back(static_cast<char>(v & 0xFF));
  s->push_back(static_cast<char>(v >> 8));
}
std::string storedZip(const std::vector<std::pair<std::string, std::string>>& files) {
  std::string out, cd;
  for (const auto& [name, data] : files) {
    const uint32_t offset = static_cast<uint32_t>(out.size()), crc = crc32(data);
    const uint32_t n = static_cast<uint32_t>(data.size());
    pack32(&out, 0x04034b50u);
    pack16(&out, 20), pack16(&out, 0), pack16(&out, 0), pack16(&out, 0), pack16(&out, 0x21);
    pack32(&out, crc), pack32(&out, n), pack32(&out, n);
    pack16(&out, static_cast<uint16_t>(name.size())), pack16(&out, 0);
    out += name + data;
    pack32(&cd, 0x02014b50u);
    pack16(&cd, 20), pack16(&cd, 20), pack16(&cd, 0), pack16(&cd, 0), pack16(&cd, 0);
    pack16(&cd, 0x21), pack32(&cd, crc), pack32(&cd, n), pack32(&cd, n);
    pack16(&cd, static_cast<uint16_t>(name.size())), pack16(&cd, 0), pack16(&cd, 0);
    pack16(&cd, 0), pack16(&cd, 0), pack32(&cd, 0), pack32(&cd, offset);
    cd += name;
  }
  const uint32_t cd_offset = static_cast<uint32_t>(out.size());
  out += cd;
  pack32(&out, 0x06054b50u);
  pack16(&out, 0), pack16(&out, 0);
  pack16(&out, static_cast<uint16_t>(files.size())),
      pack16(&out, static_cast<uint16_t>(files.size()));
  pack32(&out, static_cast<uint32_t>(cd.size())), pack32(&out, cd_offset), pack16(&out, 0);
  return out;
}

std::string threeMf(const Box& b) {
  std::ostringstream m;
  m << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<model unit=\"millimeter\" xml:lang=\"en-US\" "
       "xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\">\n<resources>\n"
       "<object id=\"1\" type=\"model\">\n<mesh>\n<vertices>\n";
  for (int i = 0; i < 8; ++i) {
    const auto c = b.corner(i);
    m << "<vertex x=\"" << c.x() << "\" y=\"" << c.y() << "\" z=\"" << c.z() << "\" />\n";
  }
  m << "</vertices>\n<triangles>\n";
  for (const auto& t : boxTriangles()) {
    m << "<triangle v1=\"" << t[0] << "\" v2=\"" << t[1] << "\" v3=\"" << t[2] << "\" />\n";
  }
  m << "</triangles>\n</mesh>\n</object>\n</resources>\n<build>\n<item objectid=\"1\" />\n"
       "</build>\n</model>\n";
  const std::string types =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Types xmlns=\"http://schemas.openxmlformats"
      ".org/package/2006/content-types\"><Default Extension=\"rels\" ContentType=\"application/"
      "vnd.openxmlformats-package.relationships+xml\"/><Default Extension=\"model\" ContentType"
      "=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/></Types>\n";
  const std::string rels =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Relationships xmlns=\"http://schemas."
      "openxmlformats.org/package/2006/relationships\"><Relationship Target=\"/3D/3DModel.model\""
      " Id=\"rel0\" Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>"
      "</Relationships>\n";
  return storedZip(
      {{"[Content_Types].xml", types}, {"_rels/.rels", rels}, {"3D/3DModel.model", m.str()}});
}

// ---- checks -----------------------------------------------------------------------------------

void expectBadInput(const std::string& path, const std::string& what,
                    const MeshReadOptions& opt = {}) {
  try {
    readMesh(path, opt);
    ADD_FAILURE() << what << ": no error for " << path;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadInput) << what;
    const std::string msg = e.what();
    EXPECT_NE(msg.find(fs::path(path).filename().string()), std::string::npos)
        << what << ": message does not name the file: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << what << ": not one line: " << msg;
  }
}

void expectCube(const MeshReadResult& r, const std::string& what, double edge = 10.0) {
  EXPECT_EQ(r.mesh.vertices.size(), 8u) << what;
  EXPECT_EQ(r.mesh.triangles.size(), 12u) << what;
  EXPECT_TRUE(r.topology.closed()) << what;
  EXPECT_TRUE(r.topology.oriented()) << what;
  EXPECT_TRUE(r.warnings.empty()) << what << ": " << (r.warnings.empty() ? "" : r.warnings[0]);
  const Moments m = meshMoments(r.mesh);
  const double v = edge * edge * edge;
  EXPECT_NEAR(m.v, v, 1e-9 * v) << what;
  const Eigen::Vector3d c = m.centreOfMass();
  EXPECT_NEAR((c - Eigen::Vector3d::Constant(edge / 2)).norm(), 0.0, 1e-6 * edge) << what;
}

TEST(MeshIo, ReadsCubeInEachFormat) {
  TempDir dir;
  const Box b;
  expectCube(readMesh(write(dir.file("cube.obj"), objText(b))), "obj");
  expectCube(readMesh(write(dir.file("cube_ascii.stl"), asciiStl(b))), "ascii stl");
  expectCube(readMesh(write(dir.file("cube_binary.stl"), binaryStl(b))), "binary stl");
  expectCube(readMesh(write(dir.file("cube.ply"), plyText(b))), "ply");
  expectCube(readMesh(write(dir.file("cube.off"), offText(b))), "off");
  expectCube(readMesh(write(dir.file("cube.3mf"), threeMf(b))), "3mf");
  expectCube(readMesh(write(dir.file("CUBE.OBJ"), objText(b))), "upper-case extension");
}

TEST(MeshIo, UnitsAndScale) {
  TempDir dir;
  const std::string path = write(dir.file("cube.obj"), objText(Box{}));
  MeshReadOptions opt;
  opt.units = "cm";
  expectCube(readMesh(path, opt), "cm", 100.0);
  opt.units = "m";
  expectCube(readMesh(path, opt), "m", 10000.0);
  opt.units = "in";
  expectCube(readMesh(path, opt), "in", 254.0);
  opt.units = "mm";
  opt.scale = 0.5;
  expectCube(readMesh(path, opt), "scale", 5.0);
  opt.units = "cm";
  opt.scale = 2.0;
  expectCube(readMesh(path, opt), "cm and scale", 200.0);
}

TEST(MeshIo, UpAxisIsAProperRotation) {
  TempDir dir;
  // A right-angled tetrahedron with legs 10, 20, 30 along x, y, z from p0: its vertices can
  // be told apart after any rotation by their distances.
  const Eigen::Vector3d p0(1, 2, 3), size(10, 20, 30);
  std::ostringstream obj;
  obj << "v 1 2 3\nv 11 2 3\nv 1 22 3\nv 1 2 33\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  const std::string path = write(dir.file("tetra.obj"), obj.str());
  struct Case {
    const char* up;
    int axis;
    double sign;
  };
  for (const Case c : {Case{"z", 2, 1}, Case{"-z", 2, -1}, Case{"y", 1, 1}, Case{"-y", 1, -1},
                       Case{"x", 0, 1}, Case{"-x", 0, -1}}) {
    MeshReadOptions opt;
    opt.up = c.up;
    const MeshReadResult r = readMesh(path, opt);
    EXPECT_TRUE(r.warnings.empty()) << c.up;  // no "inside out" flip: the rotation is proper
    EXPECT_NEAR(meshMoments(r.mesh).v, 1000.0, 1e-9) << c.up;
    ASSERT_EQ(r.mesh.vertices.size(), 4u);
    Eigen::Vector3d lo, hi;
    ASSERT_TRUE(r.mesh.bounds(&lo, &hi));
    // The chosen input axis now points up: output z = sign * input coordinate.
    const double in_lo = p0[c.axis], in_hi = p0[c.axis] + size[c.axis];
    EXPECT_NEAR(lo.z(), c.sign > 0 ? in_lo : -in_hi, 1e-9) << c.up;
    EXPECT_NEAR(hi.z(), c.sign > 0 ? in_hi : -in_lo, 1e-9) << c.up;
    // Identify the right-angle vertex and the leg ends; R's columns are the leg directions.
    int corner = -1;
    for (int i = 0; i < 4; ++i) {
      int legs = 0;
      for (int j = 0; j < 4; ++j) {
        const double d = (r.mesh.vertices[i] - r.mesh.vertices[j]).norm();
        for (int k = 0; k < 3; ++k) legs += std::abs(d - size[k]) < 1e-9;
      }
      if (legs == 3) corner = i;
    }
    ASSERT_GE(corner, 0) << c.up;
    Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
    for (int j = 0; j < 4; ++j) {
      const Eigen::Vector3d e = r.mesh.vertices[j] - r.mesh.vertices[corner];
      for (int k = 0; k < 3; ++k) {
        if (std::abs(e.norm() - size[k]) < 1e-9) R.col(k) = e / size[k];
      }
    }
    EXPECT_NEAR((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9) << c.up;
    EXPECT_NEAR(R.determinant(), 1.0, 1e-9) << c.up;
    Eigen::Vector3d up_in = Eigen::Vector3d::Zero();
    up_in[c.axis] = c.sign;
    EXPECT_NEAR((R * up_in - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-9) << c.up;
    EXPECT_NEAR((R * p0 - r.mesh.vertices[corner]).norm(), 0.0, 1e-9) << c.up;
  }
}

TEST(MeshIo, BadOptions) {
  TempDir dir;
  const std::string path = write(dir.file("cube.obj"), objText(Box{}));
  for (int i = 0; i < 4; ++i) {
    MeshReadOptions opt;
    if (i == 0) opt.up = "w";
    if (i == 1) opt.units = "ft";
    if (i == 2) opt.scale = 0.0;
    if (i == 3) opt.scale = std::nan("");
    std::string why;
    EXPECT_FALSE(opt.IsValid(&why)) << i;
    EXPECT_FALSE(why.empty()) << i;
    try {
      readMesh(path, opt);
      ADD_FAILURE() << "no error for options case " << i;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kBadOptions);
    }
  }
  EXPECT_TRUE(MeshReadOptions{}.IsValid(nullptr));
}

TEST(MeshIo, BadInputs) {
  TempDir dir;
  expectBadInput(dir.file("missing.obj"), "missing file");
  expectBadInput(write(dir.file("empty.obj"), ""), "empty obj");
  expectBadInput(write(dir.file("empty.stl"), ""), "empty stl");
  const std::string v3 = "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\n";
  expectBadInput(write(dir.file("bad_index.obj"), v3 + "f 1 2 99\n"), "face index out of range");
  expectBadInput(write(dir.file("bad_zero.obj"), v3 + "f 0 1 2\n"), "face index 0");
  expectBadInput(write(dir.file("bad_number.obj"),
                       "v 0 0 0\nv 1 abc 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\n"
                       "f 2 4 3\n"),
                 "non-numeric coordinate");
  expectBadInput(write(dir.file("bad_comma.obj"),
                       "v 0 0 0\nv 1,5 0 0\nv 0 1 0\nv 0 0 1\nv 1 0 0\nf 1 3 4\nf 1 4 5\n"
                       "f 1 5 3\nf 3 5 4\n"),
                 "unreferenced vertex with a comma");
  expectBadInput(write(dir.file("short_vertex.obj"), "v 0 0\n" + v3 + "f 2 3 4\n"),
                 "vertex with two coordinates");
  const std::string prose = "This is a shopping list, not a mesh.\nMilk\nBread\n";
  expectBadInput(write(dir.file("prose.obj"), prose), "text obj");
  expectBadInput(write(dir.file("prose.stl"), prose), "text stl");
  expectBadInput(write(dir.file("prose.ply"), prose), "text ply");
  expectBadInput(write(dir.file("prose.off"), prose), "text off");
  expectBadInput(write(dir.file("prose.3mf"), prose), "text 3mf");
  expectBadInput(write(dir.file("solid_garbage.stl"), "solid x\n garbage\nendsolid x\n"),
                 "ascii stl without facets");
  std::string truncated = binaryStl(Box{});
  truncated.resize(84 + 50 * 5);  // header says 12 triangles
  expectBadInput(write(dir.file("truncated.stl"), truncated), "truncated binary stl");
  expectBadInput(write(dir.file("nan.obj"),
                       "v 0 0 0\nv 10 0 nan\nv 0 10 0\nv 0 0 10\n"
                       "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"),
                 "NaN coordinate");
  expectBadInput(write(dir.file("inf.obj"),
                       "v 0 0 0\nv 10 0 1e999\nv 0 10 0\nv 0 0 10\n"
                       "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"),
                 "infinite coordinate");
  expectBadInput(write(dir.file("flat.obj"),
                       "v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\n"
                       "f 1 2 3 4\nf 1 4 3 2\n"),
                 "zero-volume flat square");
  expectBadInput(write(dir.file("points.obj"), v3), "vertices only");
  expectBadInput(write(dir.file("lines.obj"), v3 + "l 1 2\nl 2 3\n"), "lines only");
  expectBadInput(write(dir.file("cube.xyz"), objText(Box{})), "unknown extension");
  expectBadInput(write(dir.file("cube"), objText(Box{})), "no extension");
  std::string off = offText(Box{});
  off.replace(off.rfind("4 1 3 7 5"), 9, "4 1 3 7 9");
  expectBadInput(write(dir.file("bad_index.off"), off), "off face index out of range");
  std::string ply = plyText(Box{});
  ply.replace(ply.rfind("4 1 3 7 5"), 9, "4 1 3 7 9");
  expectBadInput(write(dir.file("bad_index.ply"), ply), "ply face index out of range");
  fs::create_directories(dir.file("folder.obj"));
  expectBadInput(dir.file("folder.obj"), "directory");
}

TEST(MeshIo, WarningsForOpenAndMisorientedMeshes) {
  TempDir dir;
  const MeshReadResult open = readMesh(write(dir.file("open.obj"), objText(Box{}, true)));
  EXPECT_FALSE(open.topology.closed());
  EXPECT_EQ(open.topology.boundary_edges, 4u);
  ASSERT_FALSE(open.warnings.empty());
  EXPECT_NE(open.warnings[0].find("not closed (4 boundary edges)"), std::string::npos)
      << open.warnings[0];

  std::string text = objText(Box{});
  text.replace(text.find("f 1 3 4 2"), 9, "f 1 2 4 3");  // one face flipped
  const MeshReadResult mis = readMesh(write(dir.file("misoriented.obj"), text));
  EXPECT_FALSE(mis.topology.oriented());
  bool found = false;
  for (const auto& w : mis.warnings)
    found |= w.find("not consistently oriented") != std::string::npos;
  EXPECT_TRUE(found);
}

TEST(MeshIo, InsideOutMeshIsFlippedWithWarning) {
  TempDir dir;
  std::string text;
  {
    std::istringstream in(objText(Box{}));
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("f ", 0) == 0) {  // reverse the quad
        std::istringstream f(line.substr(2));
        int a, b, c, d;
        f >> a >> b >> c >> d;
        line = "f " + std::to_string(d) + " " + std::to_string(c) + " " + std::to_string(b) + " " +
               std::to_string(a);
      }
      text += line + "\n";
    }
  }
  const MeshReadResult r = readMesh(write(dir.file("inside_out.obj"), text));
  EXPECT_NEAR(meshMoments(r.mesh).v, 1000.0, 1e-9);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("inside out"), std::string::npos);
}

// ---- writing ---------------------------------------------------------------------------------

TriMesh cubeMesh(double edge, const Eigen::Vector3d& lo) {
  TriMesh m;
  Box b;
  b.lo = lo;
  b.size = Eigen::Vector3d::Constant(edge);
  for (int i = 0; i < 8; ++i) m.vertices.push_back(b.corner(i));
  for (const auto& t : boxTriangles()) m.triangles.push_back({t[0], t[1], t[2]});
  return m;
}

TEST(MeshIo, WriteStlRoundTripAndBytes) {
  TempDir dir;
  const TriMesh m = cubeMesh(10.0, {0, 0, 0});
  const std::string a = dir.file("a.stl"), b = dir.file("b.stl");
  writeMesh(a, m);
  writeMesh(b, m, MeshFormat::kStl);
  const std::string bytes = readBytes(a);
  EXPECT_EQ(bytes, readBytes(b));
  ASSERT_EQ(bytes.size(), 84u + 50u * 12u);
  EXPECT_NE(bytes.compare(0, 5, "solid"), 0);
  uint32_t n;
  std::memcpy(&n, bytes.data() + 80, 4);
  EXPECT_EQ(n, 12u);
  // First triangle's normal and first vertex, unpacked here.
  float f[6];
  std::memcpy(f, bytes.data() + 84, sizeof f);
  EXPECT_FLOAT_EQ(f[2], -1.0f);  // bottom face looks down
  EXPECT_FLOAT_EQ(f[3], 0.0f);
  expectCube(readMesh(a), "stl round trip");
  // Only the final files remain (no temporaries).
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir.file(""))) files += e.is_regular_file();
  EXPECT_EQ(files, 2u);
}

TEST(MeshIo, WriteObjRoundTripAndPrecision) {
  TempDir dir;
  TriMesh m = cubeMesh(10.0, {0, 0, 0});
  m.vertices[0] = {0.123456789, -1e-7, 0.0};
  const std::string path = dir.file("a.obj");
  writeMesh(path, m, MeshFormat::kObj);
  const std::string text = readBytes(path);
  EXPECT_NE(text.find("v 0.123456789 -1e-07 0\n"), std::string::npos) << text.substr(0, 200);
  EXPECT_NE(text.find("f 1 3 4\n"), std::string::npos);
  writeMesh(path, cubeMesh(10.0, {0, 0, 0}), MeshFormat::kObj);  // overwrite
  expectCube(readMesh(path), "obj round trip");
}

TEST(MeshIo, Write3mfRoundTripDeterministic) {
  TempDir dir;
  const TriMesh m = cubeMesh(10.0, {0, 0, 0});
  const std::string a = dir.file("a.3mf"), b = dir.file("b.3mf");
  writeMesh(a, m, MeshFormat::k3mf);
  writeMesh(b, m, MeshFormat::k3mf);
  const std::string bytes = readBytes(a);
  EXPECT_EQ(bytes, readBytes(b));
  ASSERT_GT(bytes.size(), 30u);
  // The zip entries carry the fixed DOS time 1980-01-01 00:00, not the clock.
  EXPECT_EQ(bytes.compare(0, 4, "PK\x03\x04"), 0);
  EXPECT_EQ(static_cast<unsigned char>(bytes[10]), 0);
  EXPECT_EQ(static_cast<unsigned char>(bytes[11]), 0);
  EXPECT_EQ(static_cast<unsigned char>(bytes[12]), 0x21);
  EXPECT_EQ(static_cast<unsigned char>(bytes[13]), 0);
  expectCube(readMesh(a), "3mf round trip");
}

TEST(MeshIo, WriteIntoMissingDirectoryFails) {
  TempDir dir;
  const std::string path = dir.file("no/such/dir/out.stl");
  for (MeshFormat f : {MeshFormat::kStl, MeshFormat::kObj, MeshFormat::k3mf}) {
    try {
      writeMesh(path, cubeMesh(10.0, {0, 0, 0}), f);
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kIo);
    }
    EXPECT_FALSE(fs::exists(path));
    EXPECT_FALSE(fs::exists(dir.file("no")));
  }
}

TEST(MeshIo, FormatNames) {
  EXPECT_EQ(parseMeshFormat("stl"), MeshFormat::kStl);
  EXPECT_EQ(parseMeshFormat("OBJ"), MeshFormat::kObj);
  EXPECT_EQ(parseMeshFormat("3mf"), MeshFormat::k3mf);
  EXPECT_STREQ(extensionOf(MeshFormat::kStl), ".stl");
  EXPECT_STREQ(extensionOf(MeshFormat::kObj), ".obj");
  EXPECT_STREQ(extensionOf(MeshFormat::k3mf), ".3mf");
  try {
    parseMeshFormat("fbx");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadOptions);
  }
}

// ---- the shipped samples keep their promise (docs/samples.md) ------------------------------

TEST(MeshIo, ShippedSamples) {
  const std::string dir = std::string(SFCARVE_SOURCE_DIR) + "/vdb_samples/";
  for (const std::string name : {"tower", "spheres", "ellipsoid"}) {
    SCOPED_TRACE(name);
    const std::string obj = dir + name + ".obj";
    ASSERT_TRUE(fs::exists(obj)) << obj;
    EXPECT_TRUE(fs::exists(dir + name + ".vdb"));
    const MeshReadResult r = readMesh(obj);
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.size();
    EXPECT_TRUE(r.topology.closed());
    EXPECT_TRUE(r.topology.oriented());
    EXPECT_EQ(r.topology.degenerate_triangles, 0u);
    ASSERT_EQ(r.topology.shells.size(), 1u);
    EXPECT_FALSE(r.topology.shells[0].is_void);
    const Moments m = meshMoments(r.mesh);
    EXPECT_GT(m.v, 1000.0);
    const ContactRegion c = contactRegion(r.mesh, ContactOptions{0.1});
    EXPECT_FALSE(c.pointed());
    const Eigen::Vector2d com = m.centreOfMass().head<2>();
    const double margin = signedMargin(c.hull, com);
    if (name != "ellipsoid") {
      EXPECT_GT(c.area_mm2, 20.0);  // a real contact disc
      EXPECT_LT(margin, -1.0) << "centre of mass must project outside the support polygon";
    } else {
      EXPECT_GT(c.area_mm2, 0.5);  // a tiny flat for the spin point
      EXPECT_LT(c.area_mm2, 200.0);
      // Tilted: the centre of mass is not above the spin point, the principal axes are tilted.
      EXPECT_GT((com - c.centroid).norm(), 1.0);
    }
  }
}

TEST(MeshIo, TextCoordinatesKeepFarModels) {
  EXPECT_EQ(formatMeshCoordinate(1.0 / 3.0), "0.333333333");  // below 1e4 mm: as before
  EXPECT_EQ(formatMeshCoordinate(-12.5), "-12.5");
  EXPECT_EQ(formatMeshCoordinate(1e8 + 0.125), "100000000.125");  // every double from 1e4 on
  EXPECT_EQ(std::stod(formatMeshCoordinate(1e8 + 1.0 / 3.0)), 1e8 + 1.0 / 3.0);
  EXPECT_EQ(meshCoordinateRoundingMm(MeshFormat::kStl, 1e8), 4.0);  // float32: 8 mm steps
  EXPECT_EQ(meshCoordinateRoundingMm(MeshFormat::kStl, 1e7), 0.5);
  EXPECT_LT(meshCoordinateRoundingMm(MeshFormat::kObj, 1e8), 1e-8);
  EXPECT_NEAR(meshCoordinateRoundingMm(MeshFormat::k3mf, 50.0), 5e-8, 1e-20);
}

}  // namespace
}  // namespace sfcarve
