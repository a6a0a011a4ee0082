// fuzz_readers: a deterministic mutation fuzzer of sfcarve's input readers, in process.
//
// For each format (obj stl ply off 3mf vdb) it builds small seed files (a generated cube in
// every encoding, the first KB of the shipped vdb_samples/tower.obj), applies seeded mutations
// (bit flips, truncations, byte insertions and deletions, number swaps, header count edits,
// chunk duplication) and feeds each input to the reader (readMesh / readLevelSet). Success and
// sfcarve::Error are fine; any other exception is a failure (exit 1); a crash kills the
// process and leaves the input in WORK/current.EXT (copy it to tests/data/fuzz/ and add it to
// tests/fuzz_regress_test.cc).
//
//   fuzz_readers [--iterations N] [--seed S] [--formats obj,stl,...] [--work DIR]
//                [--samples DIR] [--keep-failures DIR]
// Deterministic: the same N, S and samples give the same inputs. A longer run:
//   build-asan/bin/fuzz_readers --iterations 200000 --seed 7
#include <openvdb/openvdb.h>
#include <openvdb/tools/SignedFloodFill.h>

#include <cmath>

#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/io/vdb_io.h"

namespace fs = std::filesystem;
using sfcarve::TriMesh;

namespace {

std::string readFile(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

void writeFile(const std::string& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

TriMesh cube(double s) {
  TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(s * (i & 1), s * ((i >> 1) & 1), s * ((i >> 2) & 1));
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

std::string objText(const TriMesh& m) {
  std::ostringstream o;
  o << "# cube\n";
  for (const auto& v : m.vertices) o << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles) o << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  return o.str();
}

std::string offText(const TriMesh& m) {
  std::ostringstream o;
  o << "OFF\n" << m.vertices.size() << " " << m.triangles.size() << " 0\n";
  for (const auto& v : m.vertices) o << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles) o << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return o.str();
}

std::string stlAscii(const TriMesh& m) {
  std::ostringstream o;
  o << "solid cube\n";
  for (const auto& t : m.triangles) {
    o << " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const auto& v = m.vertices[size_t(t[size_t(k)])];
      o << "   vertex " << v.x() << " " << v.y() << " " << v.z() << "\n";
    }
    o << "  endloop\n endfacet\n";
  }
  o << "endsolid cube\n";
  return o.str();
}

std::string plyHeader(const TriMesh& m, const char* format) {
  std::ostringstream o;
  o << "ply\nformat " << format << " 1.0\ncomment cube\nelement vertex " << m.vertices.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nelement face "
    << m.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  return o.str();
}

std::string plyAscii(const TriMesh& m) {
  std::ostringstream o;
  o << plyHeader(m, "ascii");
  for (const auto& v : m.vertices) o << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles) o << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return o.str();
}

std::string plyBinary(const TriMesh& m) {
  std::string o = plyHeader(m, "binary_little_endian");
  for (const auto& v : m.vertices)
    for (int k = 0; k < 3; ++k) {
      const float f = float(v[k]);
      o.append(reinterpret_cast<const char*>(&f), 4);
    }
  for (const auto& t : m.triangles) {
    o.push_back(3);
    for (int k = 0; k < 3; ++k) o.append(reinterpret_cast<const char*>(&t[size_t(k)]), 4);
  }
  return o;
}

// Bytes of a file written by one of our writers.
std::string viaFile(const std::string& work, const std::string& ext,
                    const std::function<void(const std::string&)>& write) {
  const std::string p = (fs::path(work) / ("seed" + ext)).string();
  write(p);
  std::string b = readFile(p);
  fs::remove(p);
  return b;
}

// The first `n` bytes of a text file, cut at a line end.
std::string headOf(const std::string& path, size_t n) {
  std::string b = readFile(path);
  if (b.size() > n) b.resize(n);
  const size_t nl = b.rfind('\n');
  if (nl != std::string::npos) b.resize(nl + 1);
  return b;
}

const char* const kNumbers[] = {"0",          "-1",         "1e38",       "-1e38", "nan",
                                "inf",        "4294967295", "2147483648", "-2147483649",
                                "99999999999", "3",         "255",        "1e-45", "65536",
                                "18446744073709551615",     "1.5",        "-0",    "9"};

std::string mutate(std::string b, std::mt19937_64& rng) {
  auto uni = [&](size_t n) { return n == 0 ? size_t(0) : size_t(rng() % n); };
  const int count = 1 + int(rng() % 3);
  for (int m = 0; m < count; ++m) {
    switch (rng() % 8) {
      case 0:  // bit flips
        for (int k = 1 + int(rng() % 8); k > 0 && !b.empty(); --k) b[uni(b.size())] ^= char(1 << (rng() % 8));
        break;
      case 1:  // truncate
        b.resize(uni(b.size() + 1));
        break;
      case 2: {  // insert random bytes
        std::string ins(1 + uni(16), '\0');
        for (auto& c : ins) c = char(rng());
        b.insert(uni(b.size() + 1), ins);
        break;
      }
      case 3: {  // delete a range
        if (b.empty()) break;
        const size_t at = uni(b.size());
        b.erase(at, 1 + uni(std::min<size_t>(64, b.size() - at)));
        break;
      }
      case 4:    // swap a number anywhere
      case 5: {  // edit a count in the header (first 256 bytes)
        const size_t limit = (m % 2 == 0 && (rng() & 1)) ? std::min<size_t>(256, b.size()) : b.size();
        std::vector<std::pair<size_t, size_t>> runs;
        for (size_t i = 0; i < limit;) {
          if (std::isdigit(static_cast<unsigned char>(b[i]))) {
            size_t j = i;
            while (j < b.size() && (std::isdigit(static_cast<unsigned char>(b[j])) || b[j] == '.')) ++j;
            runs.emplace_back(i, j - i);
            i = j;
          } else {
            ++i;
          }
        }
        if (runs.empty()) break;
        const auto [at, len] = runs[uni(runs.size())];
        b.replace(at, len, kNumbers[uni(std::size(kNumbers))]);
        break;
      }
      case 6: {  // duplicate a chunk
        if (b.empty()) break;
        const size_t at = uni(b.size());
        const std::string chunk = b.substr(at, 1 + uni(128));
        b.insert(uni(b.size() + 1), chunk);
        break;
      }
      default: {  // overwrite a binary word with an extreme value
        if (b.size() < 4) break;
        const uint32_t vals[] = {0u, 0xFFFFFFFFu, 0x7FFFFFFFu, 0x80000000u, 0x7F800000u, 0x7FC00000u, 1000000000u};
        const uint32_t v = vals[uni(std::size(vals))];
        std::memcpy(&b[uni(b.size() - 3)], &v, 4);
        break;
      }
    }
  }
  return b;
}

// A level-set sphere of radius 3 on 0.5 voxels, band 1 (set voxel by voxel: cheap to compile).
openvdb::FloatGrid::Ptr smallSphere() {
  auto g = openvdb::FloatGrid::create(1.0f);
  g->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
  g->setGridClass(openvdb::GRID_LEVEL_SET);
  g->setName("surface");
  auto acc = g->getAccessor();
  for (int i = -9; i <= 9; ++i)
    for (int j = -9; j <= 9; ++j)
      for (int k = -9; k <= 9; ++k) {
        const float d = 0.5f * std::sqrt(float(i * i + j * j + k * k)) - 3.0f;
        if (std::abs(d) < 1.0f) acc.setValue(openvdb::Coord(i, j, k), d);
      }
  openvdb::tools::signedFloodFill(g->tree());
  return g;
}

struct Format {
  std::string name, ext;
  std::vector<std::string> seeds;
};

}  // namespace

int main(int argc, char** argv) {
  long iterations = 2000;
  uint64_t seed = 1;
  std::string formats = "obj,stl,ply,off,3mf,vdb";
  std::string work = (fs::temp_directory_path() / ("sfcarve_fuzz_" + std::to_string(::getpid()))).string();
  std::string samples = SFCARVE_SOURCE_DIR "/vdb_samples";
  std::string keep;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--iterations") iterations = std::atol(v.c_str());
    else if (a == "--seed") seed = std::strtoull(v.c_str(), nullptr, 10);
    else if (a == "--formats") formats = v;
    else if (a == "--work") work = v;
    else if (a == "--samples") samples = v;
    else if (a == "--keep-failures") keep = v;
    else {
      std::fprintf(stderr, "fuzz_readers: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  fs::create_directories(work);
  openvdb::initialize();
  const TriMesh c = cube(10.0);
  std::vector<Format> all;
  all.push_back({"obj", ".obj", {objText(c), headOf(samples + "/tower.obj", 2048)}});
  all.push_back({"stl", ".stl", {stlAscii(c), viaFile(work, ".stl", [&](const std::string& p) { sfcarve::writeMesh(p, c); })}});
  all.push_back({"ply", ".ply", {plyAscii(c), plyBinary(c)}});
  all.push_back({"off", ".off", {offText(c)}});
  all.push_back({"3mf", ".3mf", {viaFile(work, ".3mf", [&](const std::string& p) { sfcarve::writeMesh(p, c, sfcarve::MeshFormat::k3mf); })}});
  all.push_back({"vdb", ".vdb", {viaFile(work, ".vdb", [&](const std::string& p) {
                   auto g = smallSphere();
                   sfcarve::writeVdb(p, {g}, openvdb::MetaMap());
                 })}});
  int failures = 0;
  for (const Format& f : all) {
    if (("," + formats + ",").find("," + f.name + ",") == std::string::npos) continue;
    long ok = 0, errors = 0;
    const std::string path = (fs::path(work) / ("current" + f.ext)).string();
    for (long i = 0; i < iterations; ++i) {
      std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + uint64_t(i) * 7919 + std::hash<std::string>()(f.name) % 1000003);
      const std::string input = i < long(f.seeds.size()) ? f.seeds[size_t(i)] : mutate(f.seeds[size_t(rng() % f.seeds.size())], rng);
      writeFile(path, input);
      std::string failure;
      bool read = false;
      try {
        if (f.name == "vdb") sfcarve::readLevelSet(path);
        else sfcarve::readMesh(path);
        ++ok;
        read = true;
      } catch (const sfcarve::Error&) {
        ++errors;
      } catch (const std::exception& e) {
        failure = std::string("unexpected exception: ") + e.what();
      } catch (...) {
        failure = "unexpected non-std exception";
      }
      if (i == 0 && failure.empty() && !read) failure = "the generated seed does not read";
      if (!failure.empty()) {
        ++failures;
        std::fprintf(stderr, "fuzz_readers: %s input %ld (seed %llu): %s\n", f.name.c_str(), i,
                     static_cast<unsigned long long>(seed), failure.c_str());
        if (!keep.empty()) {
          fs::create_directories(keep);
          writeFile((fs::path(keep) / (f.name + "_" + std::to_string(seed) + "_" + std::to_string(i) + f.ext)).string(), input);
        }
      }
    }
    std::printf("fuzz_readers: %-3s %ld inputs: %ld read, %ld sfcarve::Error, failures so far %d\n",
                f.name.c_str(), iterations, ok, errors, failures);
  }
  fs::remove_all(work);
  return failures == 0 ? 0 : 1;
}
