// Tests of section.{h,cc}: pixel classes on hand-made meshes with known sections, the PNG
// writer, and `sfcarve section` on a carved sample compared with the carve's grids.
#include "sfcarve/check/section.h"

#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <png.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "sfcarve/core/error.h"
#include "test_meshes.h"
#include "sfcarve/check/detail/bitmap_font.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

fs::path work() {
  const fs::path d = fs::temp_directory_path() / "sfcarve_section_test" /
                     ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::create_directories(d);
  return d;
}

// A 10 mm cube [0,10]^3 with an inward-facing box void [vlo, vhi].
TriMesh cubeWithVoid(const Eigen::Vector3d& vlo, const Eigen::Vector3d& vhi) {
  TriMesh m = testing::makeBox({0, 0, 0}, {10, 10, 10});
  m.append(testing::makeBox(vlo, vhi), /*flip=*/true);
  return m;
}

TEST(Section, CubeWithCentredVoidCounts) {
  SectionOptions o;
  o.axis = 2;
  o.at_mm = 5.0;
  o.pixel_mm = 0.1;
  const SectionResult r = sectionMesh(cubeWithVoid({3, 3, 3}, {7, 7, 7}), {}, "", o);
  // Void 4 x 4 mm = 40 x 40 pixels, material 100^2 - 40^2 (one row/column of slack each).
  EXPECT_GE(r.counts[int(PixelClass::kVoid)], 39 * 39);
  EXPECT_LE(r.counts[int(PixelClass::kVoid)], 41 * 41);
  EXPECT_GE(r.counts[int(PixelClass::kInterior)], 99 * 99 - 41 * 41);
  EXPECT_LE(r.counts[int(PixelClass::kInterior)], 101 * 101 - 39 * 39);
  EXPECT_EQ(r.counts[int(PixelClass::kShell)], 0);  // no grid
  EXPECT_FALSE(r.has_shell_grid);
  EXPECT_EQ(int64_t(r.width) * r.height,
            r.counts[0] + r.counts[1] + r.counts[2] + r.counts[3]);
  EXPECT_EQ(r.rgb.size(), size_t(r.width) * r.height * 3);
}

// The .vdb beside a mesh is read like every .vdb (vdb_io.h): a corrupt file that makes OpenVDB
// abort in-process (a fuzz finding) is an error naming it, not a crash and not "no shell grid";
// a missing file is "no shell grid"; a readable file without a `shell` grid too.
TEST(Section, ShellGridIsReadThroughTheProbingReader) {
  SectionOptions o;
  o.at_mm = 5.0;
  o.pixel_mm = 0.25;
  const TriMesh m = cubeWithVoid({3, 3, 3}, {7, 7, 7});
  const fs::path corrupt =
      fs::path(SFCARVE_SOURCE_DIR) / "tests/data/fuzz/vdb_corrupt_openvdb_invalid_free.vdb";
  ASSERT_TRUE(fs::exists(corrupt));
  try {
    sectionMesh(m, {}, corrupt.string(), o);
    ADD_FAILURE() << "a corrupt .vdb was taken as no shell grid";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadInput);
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(sectionMesh(m, {}, (work() / "missing.vdb").string(), o).has_shell_grid);
  openvdb::initialize();
  auto other = openvdb::FloatGrid::create(1.0f);
  other->setName("cells");
  const fs::path no_shell = work() / "no_shell.vdb";
  openvdb::io::File(no_shell.string()).write({other});
  EXPECT_FALSE(sectionMesh(m, {}, no_shell.string(), o).has_shell_grid);
  auto shell = openvdb::FloatGrid::create(1.0f);  // background +1: everything is "shell"
  shell->setName("shell");
  const fs::path with_shell = work() / "with_shell.vdb";
  openvdb::io::File(with_shell.string()).write({shell});
  const SectionResult r = sectionMesh(m, {}, with_shell.string(), o);
  EXPECT_TRUE(r.has_shell_grid);
  EXPECT_GT(r.counts[int(PixelClass::kShell)], 0);
  EXPECT_EQ(r.counts[int(PixelClass::kInterior)], 0);
}

// Off-centre void; every axis: a void pixel's world point lies in the void box, a material
// pixel's in the cube but not in the box (checks the plane frames and worldOf).
TEST(Section, FramesMapPixelsToWorld) {
  const Eigen::Vector3d vlo(1, 2, 6), vhi(3, 5, 8.5);
  const TriMesh m = cubeWithVoid(vlo, vhi);
  for (int axis = 0; axis < 3; ++axis) {
    SectionOptions o;
    o.axis = axis;
    o.at_mm = (vlo[axis] + vhi[axis]) / 2;
    o.pixel_mm = 0.1;
    const SectionResult r = sectionMesh(m, {}, "", o);
    int64_t voids = 0, bad = 0;
    for (int j = 0; j < r.height; ++j)
      for (int i = 0; i < r.width; ++i) {
        const Eigen::Vector3d w = r.worldOf(i, j);
        EXPECT_NEAR(w[axis], o.at_mm, 1e-12);
        const bool in_box = (w.array() > vlo.array()).all() && (w.array() < vhi.array()).all();
        const bool in_cube = (w.array() > 0).all() && (w.array() < 10).all();
        const PixelClass c = r.at(i, j);
        if (c == PixelClass::kVoid) ++voids;
        bool on_plane = false;  // a centre on a face plane may go either way
        for (int k = 0; k < 3; ++k)
          for (double b : {0.0, 10.0, vlo[k], vhi[k]}) on_plane |= std::abs(w[k] - b) < 1e-6;
        if (on_plane) continue;
        const PixelClass want =
            in_box ? PixelClass::kVoid : in_cube ? PixelClass::kInterior : PixelClass::kOutside;
        bad += c != want;
      }
    const int64_t expect = int64_t(std::llround(
        ((vhi - vlo).prod() / (vhi[axis] - vlo[axis])) / (o.pixel_mm * o.pixel_mm)));
    EXPECT_NEAR(double(voids), double(expect), 0.1 * double(expect)) << "axis " << axis;
    EXPECT_EQ(bad, 0) << "axis " << axis;
  }
}

TEST(Section, PlaneMissingTheModelIsBadInput) {
  SectionOptions o;
  o.axis = 0;
  o.at_mm = 12.0;
  try {
    sectionMesh(cubeWithVoid({3, 3, 3}, {7, 7, 7}), {}, "", o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadInput);
    EXPECT_NE(std::string(e.what()).find("misses the model"), std::string::npos) << e.what();
  }
  o.at_mm = 5.0;
  o.max_pixels = 3;
  EXPECT_FALSE(o.IsValid(nullptr));
}

// Reads an RGB PNG back with libpng.
bool readPng(const std::string& path, int* w, int* h, std::vector<uint8_t>* rgb) {
  std::FILE* fp = std::fopen(path.c_str(), "rb");
  if (!fp) return false;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(fp);
    return false;
  }
  png_init_io(png, fp);
  png_read_info(png, info);
  *w = int(png_get_image_width(png, info));
  *h = int(png_get_image_height(png, info));
  const bool ok = png_get_color_type(png, info) == PNG_COLOR_TYPE_RGB &&
                  png_get_bit_depth(png, info) == 8;
  rgb->assign(size_t(*w) * *h * 3, 0);
  for (int r = 0; r < *h; ++r) png_read_row(png, &(*rgb)[size_t(r) * *w * 3], nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(fp);
  return ok;
}

TEST(Section, PngRoundTrip) {
  SectionOptions o;
  o.at_mm = 5.0;
  o.max_pixels = 64;
  const SectionResult r = sectionMesh(cubeWithVoid({3, 3, 3}, {7, 7, 7}), {}, "", o);
  const std::string p = (work() / "cube.png").string();
  writeSectionPng(p, r);
  int w = 0, h = 0;
  std::vector<uint8_t> rgb;
  ASSERT_TRUE(readPng(p, &w, &h, &rgb));
  EXPECT_EQ(w, r.width);
  EXPECT_EQ(h, r.height);
  EXPECT_EQ(rgb, r.rgb);
  // The pixel at the cube's centre (5, 5) is void red (the legend strip lies under the section).
  const int j = int(std::floor((5.0 - r.v0_mm) / r.pixel_mm));
  const int i = int(std::floor((5.0 - r.u0_mm) / r.pixel_mm));
  const size_t c = (size_t(h - 1 - j) * w + i) * 3;
  EXPECT_EQ(int(rgb[c]), 220);
  EXPECT_EQ(int(rgb[c + 1]), 40);
  EXPECT_EQ(int(rgb[c + 2]), 40);
}

// Where `text` is drawn in black in the bitmap font at `scale` within PNG rows [row0, row1) of
// an RGB picture (rows top first): every set font pixel black, every unset one not black.
bool findText(const std::vector<uint8_t>& rgb, int w, int row0, int row1, const std::string& text,
              int scale) {
  const auto black = [&](int x, int y) {
    const uint8_t* p = &rgb[(size_t(y) * w + x) * 3];
    return p[0] == 0 && p[1] == 0 && p[2] == 0;
  };
  const int tw = detail::textWidth(text, scale), th = detail::kGlyphHeight * scale;
  for (int y0 = std::max(0, row0); y0 + th <= row1; ++y0)
    for (int x0 = 0; x0 + tw <= w; ++x0) {
      bool ok = true;
      for (size_t k = 0; k < text.size() && ok; ++k)
        for (int y = 0; y < detail::kGlyphHeight && ok; ++y)
          for (int x = 0; x < detail::kGlyphWidth && ok; ++x)
            ok = black(x0 + (int(k) * detail::kGlyphAdvance + x) * scale, y0 + y * scale) ==
                 detail::glyphPixel(text[k], x, y);
      if (ok) return true;
    }
  return false;
}

// PNG rows (top first) of the legend strip: those under the lowest row holding any material.
int legendTopRow(const SectionResult& r) {
  for (int j = 0; j < r.height; ++j)
    for (int i = 0; i < r.width; ++i)
      if (r.at(i, j) != PixelClass::kOutside) return r.height - j;
  return 0;
}

int64_t countColour(const std::vector<uint8_t>& rgb, int w, int row0, int row1, int cr, int cg,
                    int cb) {
  int64_t n = 0;
  for (int y = row0; y < row1; ++y)
    for (int x = 0; x < w; ++x) {
      const uint8_t* p = &rgb[(size_t(y) * w + x) * 3];
      n += p[0] == cr && p[1] == cg && p[2] == cb;
    }
  return n;
}

// The legend under the section: a black scale bar as long as scale_bar_mm, labelled with its
// length, and a swatch or mark with the name of every colour, all below the model.
TEST(Section, LegendAndLabelledScaleBarLieUnderTheSection) {
  SectionMarks marks;
  marks.support_polygon = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  marks.predicted_com = {5, 5, 5};
  marks.measured_com = {5, 5, 5.2};
  marks.has_marks = true;
  SectionOptions o;
  o.axis = 1;
  o.at_mm = 5.0;
  o.pixel_mm = 0.05;  // 10 mm cube: 232 pixels wide
  const SectionResult r = sectionMesh(cubeWithVoid({3, 3, 3}, {7, 7, 7}), marks, "", o);
  const int top = legendTopRow(r), s = detail::labelScale(r.width);
  ASSERT_GT(r.height - top, 2 * 7 * s) << "no room under the section for a legend";
  // The scale bar: a black run in the strip as long as the bar (2 mm at 0.05 mm: 40 pixels).
  EXPECT_EQ(r.scale_bar_mm, 2.0);  // the largest 1-2-5 step within a quarter of 11.6 mm
  const int bar = int(std::lround(r.scale_bar_mm / r.pixel_mm));
  int runs = 0;
  for (int y = top; y < r.height; ++y)
    for (int x = 0, n = 0; x <= r.width; ++x) {
      const bool b = x < r.width && r.rgb[(size_t(y) * r.width + x) * 3] == 0 &&
                     r.rgb[(size_t(y) * r.width + x) * 3 + 1] == 0 &&
                     r.rgb[(size_t(y) * r.width + x) * 3 + 2] == 0;
      if (b) ++n;
      if (!b && n > 0) {
        runs += std::abs(n - bar) <= 1;
        n = 0;
      }
    }
  EXPECT_GE(runs, 1) << "no black run of " << bar << " pixels under the section";
  for (const char* label : {"2 mm", "section y = 5.00 mm", "solid interior", "void",
                            "support extent", "com predicted", "com measured"})
    EXPECT_TRUE(findText(r.rgb, r.width, top, r.height, label, s)) << "label '" << label << "'";
  EXPECT_FALSE(findText(r.rgb, r.width, top, r.height, "uncarved shell", s)) << "no shell grid";
  EXPECT_FALSE(findText(r.rgb, r.width, 0, top, "void", s)) << "legend over the section";
  // The swatches and marks in their colours.
  EXPECT_GE(countColour(r.rgb, r.width, top, r.height, 220, 40, 40), 9 * 5);    // void
  EXPECT_GE(countColour(r.rgb, r.width, top, r.height, 222, 200, 160), 9 * 5);  // interior
  EXPECT_GT(countColour(r.rgb, r.width, top, r.height, 0, 160, 0), 10);         // support
  EXPECT_GT(countColour(r.rgb, r.width, top, r.height, 0, 70, 230), 10);        // predicted
  EXPECT_GT(countColour(r.rgb, r.width, top, r.height, 200, 0, 200), 10);       // measured
  // The legend adds rows outside the model: every pixel still has a class.
  EXPECT_EQ(int64_t(r.width) * r.height,
            r.counts[0] + r.counts[1] + r.counts[2] + r.counts[3]);
}

int runCli(const std::string& args) {
  const std::string cmd = std::string(SFCARVE_BINARY_DIR) + "/bin/sfcarve " + args +
                          " > " + (work() / "stdout.txt").string() + " 2>&1";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

openvdb::FloatGrid::Ptr readGrid(const std::string& path, const std::string& name) {
  openvdb::initialize();
  openvdb::io::File f(path);
  f.open(false);
  auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid(name));
  f.close();
  return g;
}

// A coarse tower carve: the section through the measured centre of mass shows voids exactly
// where the grids have them (voids grid < 0) and only in carved cells (cells grid < 0.5).
TEST(SectionCli, TowerVoidsMatchTheGrids) {
  const fs::path d = work();
  const std::string tower = std::string(SFCARVE_SOURCE_DIR) + "/vdb_samples/tower.obj";
  ASSERT_EQ(runCli("carve " + tower + " --goal stand --cell 2.5 --min-margin 0 --threads 2 -o " +
                   (d / "out").string()), 0);
  const std::string json = (d / "out" / "tower.json").string();
  const std::string png = (d / "tower_y.png").string();
  std::ifstream jf(json);
  const nlohmann::json rep = nlohmann::json::parse(jf);
  ASSERT_GT(rep["mesh"]["carved_cells"].get<int>(), 0);
  const double at = rep["measured_on_mesh"]["com_mm"][1].get<double>();
  ASSERT_EQ(runCli("section " + json + " --axis y --at " + std::to_string(at) + " -o " + png), 0);
  int w = 0, h = 0;
  std::vector<uint8_t> rgb;
  ASSERT_TRUE(readPng(png, &w, &h, &rgb));

  SectionOptions o;
  o.axis = 1;
  o.at_mm = at;
  const SectionResult r = sectionCarve(json, o);
  EXPECT_TRUE(r.has_shell_grid);
  ASSERT_EQ(w, r.width);
  ASSERT_EQ(h, r.height);
  EXPECT_EQ(rgb, r.rgb);  // the CLI wrote the library's picture
  // With the .vdb's shell grid the legend names the uncarved shell too.
  const int s = detail::labelScale(w);
  EXPECT_TRUE(findText(rgb, w, legendTopRow(r), h, "uncarved shell", s));
  char bar[32];
  std::snprintf(bar, sizeof bar, "%g mm", r.scale_bar_mm);
  EXPECT_TRUE(findText(rgb, w, legendTopRow(r), h, bar, s)) << bar;

  const std::string vdb = (d / "out" / "tower.vdb").string();
  auto voids = readGrid(vdb, "voids");
  auto cells = readGrid(vdb, "cells");
  ASSERT_TRUE(voids && cells);
  auto vacc = voids->getConstAccessor();
  auto cacc = cells->getConstAccessor();
  int64_t void_px = 0, void_in_grid = 0, void_in_carved_cell = 0;
  int64_t deep_void = 0, deep_void_px = 0, shell_px = 0;
  for (int j = 0; j < r.height; ++j)
    for (int i = 0; i < r.width; ++i) {
      const Eigen::Vector3d w3 = r.worldOf(i, j);
      const openvdb::Vec3d p(w3.x(), w3.y(), w3.z());
      const float sv = vacc.getValue(voids->transform().worldToIndexCellCentered(p));
      const openvdb::Coord cc = cells->transform().worldToIndexCellCentered(p);
      const bool carved_cell = cacc.isValueOn(cc) && cacc.getValue(cc) < 0.5f;
      const PixelClass c = r.at(i, j);
      if (c == PixelClass::kVoid) {
        ++void_px;
        void_in_grid += sv < 0.5f;
        void_in_carved_cell += carved_cell;
      }
      if (sv < -1.0f) {
        ++deep_void;
        deep_void_px += c == PixelClass::kVoid;
      }
      shell_px += c == PixelClass::kShell;
    }
  std::printf("section y = %.3f: %lld void pixels (%.4f with voids grid < 0.5 sample, %.4f in "
              "carved cells), %lld deep-void grid points (%.4f void pixels), %lld shell px\n",
              at, static_cast<long long>(void_px), double(void_in_grid) / double(void_px),
              double(void_in_carved_cell) / double(void_px), static_cast<long long>(deep_void),
              double(deep_void_px) / double(deep_void), static_cast<long long>(shell_px));
  ASSERT_GT(void_px, 200);
  ASSERT_GT(deep_void, 100);
  EXPECT_GT(double(void_in_grid), 0.97 * double(void_px));
  EXPECT_GT(double(void_in_carved_cell), 0.97 * double(void_px));
  EXPECT_GT(double(deep_void_px), 0.99 * double(deep_void));
  EXPECT_GT(shell_px, 100);
}

// A float carve's waterline: one row of the waterline's colour across a vertical section at the
// waterline's height (rgb rows are top first), none on a horizontal section.
TEST(Section, FloatWaterlineIsDrawnAcrossVerticalSections) {
  SectionMarks marks;
  marks.waterline_z_mm = 6.0;
  SectionOptions o;
  o.axis = 0;
  o.at_mm = 5.0;
  o.pixel_mm = 0.05;
  const SectionResult r = sectionMesh(cubeWithVoid({3, 3, 3}, {7, 7, 7}), marks, "", o);
  auto isWater = [&](int x, int row) {
    const uint8_t* p = &r.rgb[(size_t(row) * r.width + x) * 3];
    return p[0] == 0 && p[1] == 150 && p[2] == 220;
  };
  int rows = 0, at_row = -1;
  for (int row = 0; row < r.height; ++row) {
    int n = 0;
    for (int x = 0; x < r.width; ++x) n += isWater(x, row);
    if (n > r.width / 2) {
      ++rows;
      at_row = row;
    }
  }
  ASSERT_EQ(rows, 1);
  // The row's height: pixel row j (from the bottom) = height - 1 - PNG row.
  const double z = r.worldOf(0, r.height - 1 - at_row).z();
  EXPECT_NEAR(z, 6.0, r.pixel_mm);
  o.axis = 2;
  const SectionResult h = sectionMesh(cubeWithVoid({3, 3, 3}, {7, 7, 7}), marks, "", o);
  size_t water = 0;
  for (size_t k = 0; k + 2 < h.rgb.size(); k += 3)
    water += h.rgb[k] == 0 && h.rgb[k + 1] == 150 && h.rgb[k + 2] == 220;
  EXPECT_EQ(water, 0u);
}

}  // namespace
}  // namespace sfcarve
