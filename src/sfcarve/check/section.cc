#include "sfcarve/check/section.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sfcarve/core/atomic_file.h"
#include "sfcarve/core/error.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/io/vdb_io.h"
#include "sfcarve/check/slicer.h"
#include "sfcarve/check/span_raster.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/check/detail/bitmap_font.h"

namespace sfcarve {

namespace {

// Rotation world -> slicing frame q = R p: q.x = u, q.y = v, q.z = +-axis coordinate. Each is
// a proper rotation (det +1), so outward shells stay counter-clockwise in the slicer's view.
Eigen::Matrix3d frameOf(int axis) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Zero();
  if (axis == 0) {  // (y, z, x)
    r(0, 1) = 1;
    r(1, 2) = 1;
    r(2, 0) = 1;
  } else if (axis == 1) {  // (x, z, -y)
    r(0, 0) = 1;
    r(1, 2) = 1;
    r(2, 1) = -1;
  } else {
    r = Eigen::Matrix3d::Identity();
  }
  return r;
}

struct Rgb {
  uint8_t r, g, b;
};
constexpr Rgb kClassColour[kNumPixelClasses] = {
    {255, 255, 255}, {110, 110, 120}, {222, 200, 160}, {220, 40, 40}};
constexpr Rgb kSupport{0, 160, 0}, kPredicted{0, 70, 230}, kMeasured{200, 0, 200},
    kBar{0, 0, 0}, kWater{0, 150, 220};

class Canvas {
 public:
  explicit Canvas(SectionResult* r) : r_(r) {}
  // Pixel (i, j), j from the bottom.
  void set(int i, int j, Rgb c) {
    if (i < 0 || j < 0 || i >= r_->width || j >= r_->height) return;
    uint8_t* p = &r_->rgb[(size_t(r_->height - 1 - j) * r_->width + i) * 3];
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
  void dot(double x, double y, int radius, Rgb c) {
    const int xi = int(std::floor(x)), yi = int(std::floor(y));
    for (int dj = -radius; dj <= radius; ++dj)
      for (int di = -radius; di <= radius; ++di) set(xi + di, yi + dj, c);
  }
  // Line between pixel-space points (continuous pixel coordinates).
  void line(double x0, double y0, double x1, double y1, int radius, Rgb c) {
    const int n = std::max(1, int(std::ceil(std::max(std::abs(x1 - x0), std::abs(y1 - y0)))));
    for (int k = 0; k <= n; ++k) {
      const double t = double(k) / n;
      dot(x0 + t * (x1 - x0), y0 + t * (y1 - y0), radius, c);
    }
  }
  void ring(double x, double y, double radius, Rgb c) {
    for (int k = 0; k < 64; ++k) {
      const double a = 2 * M_PI * k / 64;
      dot(x + radius * std::cos(a), y + radius * std::sin(a), 0, c);
      dot(x + (radius + 1) * std::cos(a), y + (radius + 1) * std::sin(a), 0, c);
    }
  }
  void box(int i0, int j0, int w, int h, Rgb c) {
    for (int j = j0; j < j0 + h; ++j)
      for (int i = i0; i < i0 + w; ++i) set(i, j, c);
  }
  // Text in the bitmap font, its lowest glyph row on row j0, each font pixel scale x scale.
  void text(int i0, int j0, const std::string& s, int scale, Rgb c) {
    for (size_t k = 0; k < s.size(); ++k)
      for (int y = 0; y < detail::kGlyphHeight; ++y)
        for (int x = 0; x < detail::kGlyphWidth; ++x)
          if (detail::glyphPixel(s[k], x, y))
            box(i0 + (int(k) * detail::kGlyphAdvance + x) * scale,
                j0 + (detail::kGlyphHeight - 1 - y) * scale, scale, scale, c);
  }

 private:
  SectionResult* r_;
};

// The "shell" grid of the .vdb at `path`: null when there is no such file or grid (or it is
// not a float grid). A file that cannot be read is an error (readVdbGrids, vdb_io.h: the same
// child-process probe as every .vdb read).
openvdb::FloatGrid::Ptr readShellGrid(const std::string& path, const RunContext& run) {
  std::error_code ec;
  if (path.empty() || !std::filesystem::exists(path, ec)) return nullptr;
  const openvdb::GridPtrVec grids = readVdbGrids(path, "shell", run);
  return grids.empty() ? nullptr : openvdb::gridPtrCast<openvdb::FloatGrid>(grids.front());
}

// The legend strip under the section: the scale bar with its length, then one entry per
// colour or mark (symbol + label), laid out left to right in rows of the image's width.
class Legend {
 public:
  enum Symbol { kNone, kScaleBar, kSwatch, kLine, kCross, kRing };
  Legend(int width, int bar_px) : width_(width), bar_px_(bar_px), s_(detail::labelScale(width)) {}
  void add(Symbol sym, Rgb c, const std::string& label) { items_.push_back({sym, c, label}); }
  // Drops the entry and lays the others out again in the rows they need (fewer or as many).
  void remove(const std::string& label) {
    items_.erase(std::remove_if(items_.begin(), items_.end(),
                                [&](const Item& it) { return it.label == label; }),
                 items_.end());
    layout();
  }
  int rowHeight() const { return 12 * s_; }
  // Lays the items out; returns the strip's height in pixels.
  int layout() {
    const int pad = 6 * s_;
    int x = pad, row = 0;
    for (Item& it : items_) {
      const int w = symbolWidth(it) + 4 * s_ + detail::textWidth(it.label, s_);
      if (x > pad && x + w > width_ - pad) {
        x = pad;
        ++row;
      }
      it.x = x;
      it.row = row;
      x += w + 12 * s_;
    }
    rows_ = row + 1;
    return rows_ * rowHeight() + 2 * pad;
  }
  void draw(Canvas* cv) const {
    const int pad = 6 * s_, h = 7 * s_;
    for (const Item& it : items_) {
      const int j0 = pad + (rows_ - 1 - it.row) * rowHeight() + 2 * s_;  // glyph baseline row
      const int x = it.x, w = symbolWidth(it), mid = j0 + h / 2;
      switch (it.symbol) {
        case kNone:
          break;
        case kScaleBar:
          cv->box(x, j0, w, 2 * s_, it.colour);
          cv->box(x, j0, s_, h, it.colour);
          cv->box(x + w - s_, j0, s_, h, it.colour);
          break;
        case kSwatch:
          cv->box(x, j0, w, h, {0, 0, 0});
          cv->box(x + 1, j0 + 1, w - 2, h - 2, it.colour);
          break;
        case kLine:
          cv->box(x, mid - s_, w, 3 * s_ / 2 + 1, it.colour);
          break;
        case kCross:
          cv->line(x, mid, x + w - 1, mid, 0, it.colour);
          cv->line(x + w / 2, j0, x + w / 2, j0 + h - 1, 0, it.colour);
          break;
        case kRing:
          cv->ring(x + w / 2.0, mid + 0.5, h / 2.0 - 1, it.colour);
          break;
      }
      cv->text(x + w + 4 * s_, j0, it.label, s_, {0, 0, 0});
    }
  }

 private:
  struct Item {
    Symbol symbol;
    Rgb colour;
    std::string label;
    int x = 0, row = 0;
  };
  int symbolWidth(const Item& it) const {
    if (it.symbol == kNone) return -4 * s_;  // the label starts at the item's left edge
    if (it.symbol == kScaleBar) return std::max(2, bar_px_);
    return it.symbol == kSwatch ? 11 * s_ : 13 * s_;
  }
  int width_, bar_px_, s_, rows_ = 1;
  std::vector<Item> items_;
};

}  // namespace

bool SectionOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (axis < 0 || axis > 2) return fail("section axis must be x, y or z");
  if (!std::isfinite(at_mm)) return fail("section position must be finite");
  if (!std::isfinite(pixel_mm) || pixel_mm < 0.0 || pixel_mm > 100.0)
    return fail("pixel size must be in [0, 100] mm (0 = auto)");
  if (max_pixels < 16 || max_pixels > 4096) return fail("max pixels must be in [16, 4096]");
  if (!std::isfinite(margin_frac) || margin_frac < 0.0 || margin_frac > 1.0)
    return fail("margin must be in [0, 1]");
  return true;
}

Eigen::Vector3d SectionResult::worldOf(int i, int j) const {
  const double z = axis == 1 ? -at_mm : at_mm;
  const Eigen::Vector3d q(u0_mm + (i + 0.5) * pixel_mm, v0_mm + (j + 0.5) * pixel_mm, z);
  return frameOf(axis).transpose() * q;
}

SectionResult sectionMesh(const TriMesh& input, const SectionMarks& marks,
                          const std::string& vdb_path, const SectionOptions& opt,
                          const RunContext& run) {
  std::string err;
  if (!opt.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  if (input.triangles.empty()) throwError(ErrorCode::kBadInput, "mesh has no triangles");
  const Eigen::Matrix3d R = frameOf(opt.axis);
  TriMesh mesh;
  mesh.triangles = input.triangles;
  mesh.vertices.reserve(input.vertices.size());
  for (const auto& p : input.vertices) mesh.vertices.push_back(R * p);
  Eigen::Vector3d lo, hi, wlo, whi;
  mesh.bounds(&lo, &hi);
  input.bounds(&wlo, &whi);
  const double plane = opt.axis == 1 ? -opt.at_mm : opt.at_mm;
  if (plane <= lo.z() || plane >= hi.z()) {
    char b[160];
    std::snprintf(b, sizeof b, "the plane %c = %g mm misses the model (%g .. %g mm)",
                  "xyz"[opt.axis], opt.at_mm, wlo[opt.axis], whi[opt.axis]);
    throwError(ErrorCode::kBadInput, b);
  }
  const MeshTopology topo = analyzeTopology(mesh);
  std::vector<uint8_t> outer(mesh.triangles.size(), 1);
  for (const auto& s : topo.shells)
    if (s.is_void)
      for (int32_t t : s.triangles) outer[size_t(t)] = 0;

  SectionResult r;
  r.axis = opt.axis;
  r.at_mm = opt.at_mm;
  const double eu = hi.x() - lo.x(), ev = hi.y() - lo.y();
  const double ext = std::max(eu, ev) * (1.0 + 2.0 * opt.margin_frac);
  r.pixel_mm = opt.pixel_mm > 0 ? opt.pixel_mm : ext / opt.max_pixels;
  const double mu = opt.margin_frac * std::max(eu, ev);
  r.width = std::max(1, int(std::ceil((eu + 2 * mu) / r.pixel_mm)));
  const int model_height = std::max(1, int(std::ceil((ev + 2 * mu) / r.pixel_mm)));
  if (int64_t(r.width) * model_height > int64_t(4096) * 4096)
    throwError(ErrorCode::kBadOptions, "section image too large: use a larger pixel size");
  // Scale bar: the largest of 1, 2, 5 x 10^k mm within a quarter of the width.
  const double want = 0.25 * r.width * r.pixel_mm;
  double bar = std::pow(10.0, std::floor(std::log10(want)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * bar <= want) {
      bar *= m;
      break;
    }
  r.scale_bar_mm = bar;
  // The legend strip below the section (outside the model: class kOutside, like the margin).
  // Its "uncarved shell" entry is dropped below when the .vdb has no shell grid.
  char label[64];
  Legend legend(r.width, int(std::lround(bar / r.pixel_mm)));
  std::snprintf(label, sizeof label, "section %c = %.2f mm", "xyz"[opt.axis], opt.at_mm);
  legend.add(Legend::kNone, kBar, label);
  std::snprintf(label, sizeof label, "%g mm", bar);
  legend.add(Legend::kScaleBar, kBar, label);
  legend.add(Legend::kSwatch, kClassColour[int(PixelClass::kShell)], "uncarved shell");
  legend.add(Legend::kSwatch, kClassColour[int(PixelClass::kInterior)], "solid interior");
  legend.add(Legend::kSwatch, kClassColour[int(PixelClass::kVoid)], "void");
  if (marks.has_marks) {
    legend.add(Legend::kLine, kSupport, opt.axis == 2 ? "support polygon" : "support extent");
    legend.add(Legend::kCross, kPredicted, "com predicted");
    legend.add(Legend::kRing, kMeasured, "com measured");
  }
  if (marks.waterline_z_mm && opt.axis != 2) legend.add(Legend::kLine, kWater, "waterline");
  const int strip = legend.layout();
  r.height = model_height + strip;
  r.u0_mm = 0.5 * (lo.x() + hi.x()) - 0.5 * r.width * r.pixel_mm;
  r.v0_mm = 0.5 * (lo.y() + hi.y()) - (0.5 * model_height + strip) * r.pixel_mm;

  PixelGrid g;
  g.x0_mm = r.u0_mm;
  g.y0_mm = r.v0_mm;
  g.pixel_mm = r.pixel_mm;
  g.width = r.width;
  g.height = r.height;
  const MeshSlicer slicer(mesh, outer, g, plane - 0.5, 1.0, 1);
  SpanRaster material, envelope;
  SliceScratch scratch;
  slicer.slice(0, &material, &envelope, &scratch);

  r.classes.assign(size_t(r.width) * r.height, uint8_t(PixelClass::kOutside));
  for (int j = 0; j < r.height; ++j) {
    for (const Span* s = envelope.begin(j); s != envelope.end(j); ++s)
      for (int i = s->x0; i < s->x1; ++i)
        r.classes[size_t(j) * r.width + i] = uint8_t(PixelClass::kVoid);
    for (const Span* s = material.begin(j); s != material.end(j); ++s)
      for (int i = s->x0; i < s->x1; ++i)
        r.classes[size_t(j) * r.width + i] = uint8_t(PixelClass::kInterior);
  }
  if (auto shell = readShellGrid(vdb_path, run)) {
    r.has_shell_grid = true;
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(*shell);
    for (int j = 0; j < r.height; ++j)
      for (int i = 0; i < r.width; ++i) {
        uint8_t& c = r.classes[size_t(j) * r.width + i];
        if (c != uint8_t(PixelClass::kInterior)) continue;
        const Eigen::Vector3d w = r.worldOf(i, j);
        if (sampler.wsSample(openvdb::Vec3d(w.x(), w.y(), w.z())) >= 0.0f)
          c = uint8_t(PixelClass::kShell);
      }
  }
  if (!r.has_shell_grid) legend.remove("uncarved shell");  // the strip keeps its height
  for (uint8_t c : r.classes) ++r.counts[c];

  // The picture.
  r.rgb.resize(size_t(r.width) * r.height * 3);
  Canvas cv(&r);
  for (int j = 0; j < r.height; ++j)
    for (int i = 0; i < r.width; ++i)
      cv.set(i, j, kClassColour[r.classes[size_t(j) * r.width + i]]);
  auto toPix = [&](const Eigen::Vector3d& w) {
    const Eigen::Vector3d q = R * w;
    return Eigen::Vector2d((q.x() - r.u0_mm) / r.pixel_mm, (q.y() - r.v0_mm) / r.pixel_mm);
  };
  if (marks.has_marks) {
    const auto& poly = marks.support_polygon;
    if (opt.axis == 2) {
      for (size_t k = 0; k < poly.size(); ++k) {
        const auto& a = poly[k];
        const auto& b = poly[(k + 1) % poly.size()];
        const Eigen::Vector2d pa = toPix({a.x(), a.y(), marks.ground_z_mm});
        const Eigen::Vector2d pb = toPix({b.x(), b.y(), marks.ground_z_mm});
        cv.line(pa.x(), pa.y(), pb.x(), pb.y(), 1, kSupport);
      }
    } else if (!poly.empty()) {
      double ulo = 1e300, uhi = -1e300;
      for (const auto& p : poly) {
        const Eigen::Vector2d pp = toPix({p.x(), p.y(), marks.ground_z_mm});
        ulo = std::min(ulo, pp.x());
        uhi = std::max(uhi, pp.x());
      }
      const double vg = toPix({poly[0].x(), poly[0].y(), marks.ground_z_mm}).y();
      cv.line(ulo, vg - 2, uhi, vg - 2, 1, kSupport);
    }
    const Eigen::Vector2d pc = toPix(marks.predicted_com);
    cv.line(pc.x() - 7, pc.y(), pc.x() + 7, pc.y(), 0, kPredicted);
    cv.line(pc.x(), pc.y() - 7, pc.x(), pc.y() + 7, 0, kPredicted);
    const Eigen::Vector2d mc = toPix(marks.measured_com);
    cv.ring(mc.x(), mc.y(), 5, kMeasured);
  }
  if (marks.waterline_z_mm && opt.axis != 2) {
    // Across the model's part of the picture (the legend strip lies below it).
    const double vw = toPix({0.0, 0.0, *marks.waterline_z_mm}).y();
    if (vw >= strip && vw < r.height) cv.line(0, vw, r.width - 1, vw, 0, kWater);
  }
  legend.draw(&cv);
  return r;
}

SectionResult sectionCarve(const std::string& report_path, const SectionOptions& opt,
                           const RunContext& run) {
  namespace fs = std::filesystem;
  std::ifstream f(report_path, std::ios::binary);
  if (!f) throwError(ErrorCode::kBadInput, "cannot read '" + report_path + "'");
  SectionMarks marks;
  try {
    const nlohmann::json j = nlohmann::json::parse(f);
    const auto& c = j.at("contact");
    marks.ground_z_mm = c.at("ground_z_mm").get<double>();
    for (const auto& p : c.at("support_polygon_mm"))
      marks.support_polygon.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
    auto v3 = [](const nlohmann::json& a) {
      return Eigen::Vector3d(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
    };
    marks.predicted_com = v3(j.at("predicted").at("com_mm"));
    marks.measured_com = v3(j.at("measured_on_mesh").at("com_mm"));
    marks.has_marks = true;
    if (j.contains("float"))
      marks.waterline_z_mm =
          j.at("float").at("stages").at("mesh").at("waterline_z_mm").get<double>();
  } catch (const std::exception& e) {
    throwError(ErrorCode::kBadInput,
               "'" + report_path + "' is not a carve report: " + std::string(e.what()));
  }
  const fs::path stem = fs::path(report_path).replace_extension();
  std::string mesh_path;
  for (const char* ext : {".stl", ".obj", ".3mf"}) {
    const std::string p = stem.string() + ext;
    if (fs::exists(p)) {
      mesh_path = p;
      break;
    }
  }
  if (mesh_path.empty())
    throwError(ErrorCode::kBadInput, "no mesh beside '" + report_path + "' (" +
                                         stem.filename().string() + ".stl, .obj or .3mf)");
  const MeshReadResult m = readMesh(mesh_path, MeshReadOptions(), run);
  return sectionMesh(m.mesh, marks, stem.string() + ".vdb", opt, run);
}

double sectionDefaultPosition(const std::string& report_path, int axis) {
  std::ifstream f(report_path, std::ios::binary);
  if (!f) throwError(ErrorCode::kBadInput, "cannot read '" + report_path + "'");
  if (axis < 0 || axis > 2) throwError(ErrorCode::kBadOptions, "section axis must be x, y or z");
  try {
    const nlohmann::json j = nlohmann::json::parse(f);
    return j.at("measured_on_mesh").at("com_mm").at(size_t(axis)).get<double>();
  } catch (const std::exception& e) {
    throwError(ErrorCode::kBadInput,
               "'" + report_path + "' is not a carve report: " + std::string(e.what()));
  }
}

void writeSectionPng(const std::string& path, const SectionResult& r, const RunContext& run) {
  if (r.rgb.size() != size_t(r.width) * r.height * 3 || r.width <= 0 || r.height <= 0)
    throwError(ErrorCode::kBadInput, "section image has no pixels");
  writeAtomically(path, [&](const std::string& tmp) {
    std::FILE* fp = std::fopen(tmp.c_str(), "wb");
    if (!fp) throwError(ErrorCode::kIo, "cannot write '" + path + "'");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      std::fclose(fp);
      throwError(ErrorCode::kIo, "cannot write '" + path + "' (libpng)");
    }
    png_init_io(png, fp);
    png_set_IHDR(png, info, png_uint_32(r.width), png_uint_32(r.height), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int row = 0; row < r.height; ++row)
      png_write_row(png, const_cast<png_bytep>(&r.rgb[size_t(row) * r.width * 3]));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fclose(fp) != 0) throwError(ErrorCode::kIo, "cannot write '" + path + "'");
  }, run);
}

}  // namespace sfcarve
