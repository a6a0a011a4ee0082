// 3MF package writer: model XML, PrusaSlicer per-object config and a small deflating zip writer.
#include "sfcarve/io/threemf.h"

#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <limits>

#include "sfcarve/core/error.h"
#include "sfcarve/io/mesh_io.h"

namespace sfcarve {
namespace {

std::string xmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        // Control characters are not allowed in XML 1.0 attribute values.
        out += (static_cast<unsigned char>(c) < 0x20) ? ' ' : c;
    }
  }
  return out;
}

std::string num(double v) { return formatMeshCoordinate(v); }

std::string shortNum(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

void put16(std::string* s, uint32_t v) {
  s->push_back(static_cast<char>(v & 0xFF));
  s->push_back(static_cast<char>((v >> 8) & 0xFF));
}
void put32(std::string* s, uint32_t v) {
  put16(s, v & 0xFFFF);
  put16(s, v >> 16);
}

// Raw deflate (no zlib header), level 6.
std::string deflateRaw(const std::string& in) {
  z_stream zs{};
  if (deflateInit2(&zs, 6, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throwError(ErrorCode::kInternal, "3MF: deflateInit2 failed");
  std::string out(deflateBound(&zs, static_cast<uLong>(in.size())), '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = static_cast<uInt>(in.size());
  zs.next_out = reinterpret_cast<Bytef*>(&out[0]);
  zs.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&zs, Z_FINISH);
  const size_t n = zs.total_out;
  deflateEnd(&zs);
  if (rc != Z_STREAM_END) throwError(ErrorCode::kInternal, "3MF: deflate failed");
  out.resize(n);
  return out;
}

}  // namespace

uint32_t crc32Of(const std::string& data) {
  uLong c = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed large inputs in pieces.
  size_t at = 0;
  while (at < data.size()) {
    const size_t n = std::min<size_t>(data.size() - at, 1u << 30);
    c = crc32(c, reinterpret_cast<const Bytef*>(data.data() + at), static_cast<uInt>(n));
    at += n;
  }
  return static_cast<uint32_t>(c);
}

std::string zipArchive(const std::vector<std::pair<std::string, std::string>>& entries) {
  constexpr uint32_t kTime = 0, kDate = 0x21;  // 1980-01-01 00:00
  constexpr uint64_t kMax = std::numeric_limits<uint32_t>::max();
  std::string zip, dir;
  for (const auto& [name, data] : entries) {
    if (data.size() >= kMax || name.size() > 0xFFFF)
      throwError(ErrorCode::kIo, "cannot write 3MF output: entry '" + name +
                                     "' is too large for a zip archive without zip64");
    const std::string packed = deflateRaw(data);
    const uint32_t crc = crc32Of(data);
    const uint64_t offset = zip.size();
    if (offset + packed.size() + 30 + name.size() >= kMax)
      throwError(ErrorCode::kIo, "cannot write 3MF output: archive larger than 4 GiB");
    // Local file header.
    put32(&zip, 0x04034b50u);
    put16(&zip, 20);  // version needed: 2.0 (deflate)
    put16(&zip, 0);   // flags
    put16(&zip, 8);   // method: deflate
    put16(&zip, kTime);
    put16(&zip, kDate);
    put32(&zip, crc);
    put32(&zip, static_cast<uint32_t>(packed.size()));
    put32(&zip, static_cast<uint32_t>(data.size()));
    put16(&zip, static_cast<uint32_t>(name.size()));
    put16(&zip, 0);  // extra length
    zip += name;
    zip += packed;
    // Central directory entry.
    put32(&dir, 0x02014b50u);
    put16(&dir, 20);  // made by: MS-DOS, 2.0
    put16(&dir, 20);
    put16(&dir, 0);
    put16(&dir, 8);
    put16(&dir, kTime);
    put16(&dir, kDate);
    put32(&dir, crc);
    put32(&dir, static_cast<uint32_t>(packed.size()));
    put32(&dir, static_cast<uint32_t>(data.size()));
    put16(&dir, static_cast<uint32_t>(name.size()));
    put16(&dir, 0);  // extra
    put16(&dir, 0);  // comment
    put16(&dir, 0);  // disk
    put16(&dir, 0);  // internal attributes
    put32(&dir, 0);  // external attributes
    put32(&dir, static_cast<uint32_t>(offset));
    dir += name;
  }
  if (entries.size() > 0xFFFF || zip.size() + dir.size() >= kMax)
    throwError(ErrorCode::kIo, "cannot write 3MF output: archive larger than 4 GiB");
  const uint32_t dir_offset = static_cast<uint32_t>(zip.size());
  zip += dir;
  put32(&zip, 0x06054b50u);
  put16(&zip, 0);
  put16(&zip, 0);
  put16(&zip, static_cast<uint32_t>(entries.size()));
  put16(&zip, static_cast<uint32_t>(entries.size()));
  put32(&zip, static_cast<uint32_t>(dir.size()));
  put32(&zip, dir_offset);
  put16(&zip, 0);  // comment length
  return zip;
}

std::string prusaModelConfig(size_t triangles, const PrintSettings& print) {
  std::string err;
  if (!print.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  std::string s =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<config>\n"
      " <object id=\"1\" instances_count=\"1\">\n";
  auto meta = [&](const char* type, const std::string& key, const std::string& value) {
    s += std::string(type[0] == 'o' ? "  " : "   ") + "<metadata type=\"" + type + "\" key=\"" +
         key + "\" value=\"" + xmlEscape(value) + "\"/>\n";
  };
  const std::string width = shortNum(print.extrusion_width_mm);
  meta("object", "fill_density", print.fillDensityPercent());
  meta("object", "fill_pattern", print.fill_pattern);
  meta("object", "perimeters", std::to_string(print.perimeters));
  meta("object", "top_solid_layers", std::to_string(print.top_solid_layers));
  meta("object", "bottom_solid_layers", std::to_string(print.bottom_solid_layers));
  meta("object", "top_solid_min_thickness", "0");
  meta("object", "bottom_solid_min_thickness", "0");
  meta("object", "layer_height", shortNum(print.layer_height_mm));
  meta("object", "extrusion_width", width);
  meta("object", "perimeter_extrusion_width", width);
  meta("object", "external_perimeter_extrusion_width", width);
  // One volume made of all triangles (PrusaSlicer builds no volume for an object whose
  // config lists none).
  const size_t last = triangles > 0 ? triangles - 1 : 0;
  s += "  <volume firstid=\"0\" lastid=\"" + std::to_string(last) + "\">\n";
  meta("volume", "volume_type", "ModelPart");
  s += "  </volume>\n </object>\n</config>\n";
  return s;
}

std::string threeMfBytes(const TriMesh& mesh, const PrintSettings& print) {
  // Carved for Cura: no PrusaSlicer settings (Cura reads none of them; the carve's output
  // says which Cura settings to use).
  const std::string config = print.cura() ? "" : prusaModelConfig(mesh.triangles.size(), print);
  std::string model;
  model.reserve(mesh.vertices.size() * 64 + mesh.triangles.size() * 48 + 1024);
  model +=
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<model unit=\"millimeter\" xml:lang=\"en-US\" "
      "xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\">\n"
      " <metadata name=\"Application\">sfcarve</metadata>\n"
      " <resources>\n"
      "  <object id=\"1\" type=\"model\">\n"
      "   <mesh>\n"
      "    <vertices>\n";
  for (const auto& v : mesh.vertices) {
    model += "     <vertex x=\"" + num(v.x()) + "\" y=\"" + num(v.y()) + "\" z=\"" + num(v.z()) +
             "\"/>\n";
  }
  model += "    </vertices>\n    <triangles>\n";
  for (const auto& t : mesh.triangles) {
    model += "     <triangle v1=\"" + std::to_string(t[0]) + "\" v2=\"" + std::to_string(t[1]) +
             "\" v3=\"" + std::to_string(t[2]) + "\"/>\n";
  }
  model +=
      "    </triangles>\n"
      "   </mesh>\n"
      "  </object>\n"
      " </resources>\n"
      " <build>\n"
      "  <item objectid=\"1\"/>\n"
      " </build>\n"
      "</model>\n";
  const std::string types =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">\n"
      " <Default Extension=\"rels\" "
      "ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>\n"
      " <Default Extension=\"model\" "
      "ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/>\n"
      " <Default Extension=\"config\" ContentType=\"text/xml\"/>\n"
      "</Types>\n";
  const std::string rels =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\n"
      " <Relationship Target=\"/3D/3dmodel.model\" Id=\"rel0\" "
      "Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>\n"
      "</Relationships>\n";
  std::vector<std::pair<std::string, std::string>> entries = {
      {"[Content_Types].xml", types}, {"_rels/.rels", rels}, {"3D/3dmodel.model", model}};
  if (!print.cura()) entries.emplace_back("Metadata/Slic3r_PE_model.config", config);
  return zipArchive(entries);
}

}  // namespace sfcarve
