// The 3MF package writer: zip structure, CRC, PrusaSlicer per-object config, print settings.
#include "sfcarve/io/threemf.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <map>
#include <string>

#include "sfcarve/core/error.h"
#include "sfcarve/print/print_settings.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

uint32_t u16(const std::string& z, size_t at) {
  return static_cast<unsigned char>(z[at]) | (static_cast<unsigned char>(z[at + 1]) << 8);
}
uint32_t u32(const std::string& z, size_t at) { return u16(z, at) | (u16(z, at + 2) << 16); }

std::string inflateRaw(const std::string& in, size_t size) {
  std::string out(size, '\0');
  z_stream zs{};
  EXPECT_EQ(inflateInit2(&zs, -15), Z_OK);
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = static_cast<uInt>(in.size());
  zs.next_out = reinterpret_cast<Bytef*>(&out[0]);
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(inflate(&zs, Z_FINISH), Z_STREAM_END);
  inflateEnd(&zs);
  return out;
}

// Reads a zip archive through its central directory (as a slicer does): name -> content.
std::map<std::string, std::string> unzip(const std::string& z) {
  std::map<std::string, std::string> out;
  const size_t eocd = z.size() - 22;
  EXPECT_EQ(u32(z, eocd), 0x06054b50u);
  const uint32_t n = u16(z, eocd + 10);
  size_t cd = u32(z, eocd + 16);
  for (uint32_t e = 0; e < n; ++e) {
    EXPECT_EQ(u32(z, cd), 0x02014b50u);
    const uint32_t method = u16(z, cd + 10), crc = u32(z, cd + 16);
    const uint32_t packed = u32(z, cd + 20), size = u32(z, cd + 24);
    const uint32_t name_len = u16(z, cd + 28);
    const size_t local = u32(z, cd + 42);
    const std::string name = z.substr(cd + 46, name_len);
    EXPECT_EQ(u32(z, local), 0x04034b50u) << name;
    EXPECT_EQ(u16(z, local + 10), 0u) << name;     // time 00:00
    EXPECT_EQ(u16(z, local + 12), 0x21u) << name;  // date 1980-01-01
    const size_t data = local + 30 + u16(z, local + 26) + u16(z, local + 28);
    EXPECT_EQ(method, 8u);
    const std::string content = inflateRaw(z.substr(data, packed), size);
    EXPECT_EQ(crc32Of(content), crc) << name;
    out[name] = content;
    cd += 46 + name_len + u16(z, cd + 30) + u16(z, cd + 32);
  }
  return out;
}

TEST(ThreeMf, Crc32KnownValues) {
  EXPECT_EQ(crc32Of(""), 0u);
  EXPECT_EQ(crc32Of("123456789"), 0xCBF43926u);  // the standard check value
  EXPECT_EQ(crc32Of("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
}

TEST(ThreeMf, ZipRoundTrip) {
  const std::string big(100000, 'x');
  const std::string z = zipArchive({{"a.txt", "hello"}, {"dir/b.bin", big}, {"empty", ""}});
  const auto files = unzip(z);
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files.at("a.txt"), "hello");
  EXPECT_EQ(files.at("dir/b.bin"), big);
  EXPECT_EQ(files.at("empty"), "");
  EXPECT_LT(z.size(), 2000u);  // deflated
}

TEST(ThreeMf, PackageHoldsModelAndPrusaConfig) {
  const TriMesh cube = testing::makeBox({1.0, 2.0, 3.0}, {11.0, 12.0, 13.0});
  PrintSettings print;
  print.infill_fraction = 0.2;
  print.fill_pattern = "gyroid";
  print.perimeters = 4;
  print.top_solid_layers = 5;
  print.bottom_solid_layers = 6;
  print.layer_height_mm = 0.15;
  print.extrusion_width_mm = 0.5;
  const std::string bytes = threeMfBytes(cube, print);
  EXPECT_EQ(bytes, threeMfBytes(cube, print));  // deterministic
  const auto files = unzip(bytes);
  ASSERT_EQ(files.size(), 4u);
  ASSERT_TRUE(files.count("[Content_Types].xml"));
  ASSERT_TRUE(files.count("_rels/.rels"));
  ASSERT_TRUE(files.count("3D/3dmodel.model"));
  ASSERT_TRUE(files.count("Metadata/Slic3r_PE_model.config"));
  EXPECT_NE(files.at("_rels/.rels").find("Target=\"/3D/3dmodel.model\""), std::string::npos);
  const std::string& model = files.at("3D/3dmodel.model");
  EXPECT_NE(model.find("<object id=\"1\" type=\"model\">"), std::string::npos);
  EXPECT_NE(model.find("<item objectid=\"1\"/>"), std::string::npos);
  size_t vertices = 0, triangles = 0;
  for (size_t at = 0; (at = model.find("<vertex ", at)) != std::string::npos; ++at) ++vertices;
  for (size_t at = 0; (at = model.find("<triangle ", at)) != std::string::npos; ++at) ++triangles;
  EXPECT_EQ(vertices, cube.vertices.size());
  EXPECT_EQ(triangles, cube.triangles.size());

  const std::string& config = files.at("Metadata/Slic3r_PE_model.config");
  EXPECT_EQ(config, prusaModelConfig(cube.triangles.size(), print));
  for (const char* want : {
           "<object id=\"1\" instances_count=\"1\">",
           "<metadata type=\"object\" key=\"fill_density\" value=\"20%\"/>",
           "<metadata type=\"object\" key=\"fill_pattern\" value=\"gyroid\"/>",
           "<metadata type=\"object\" key=\"perimeters\" value=\"4\"/>",
           "<metadata type=\"object\" key=\"top_solid_layers\" value=\"5\"/>",
           "<metadata type=\"object\" key=\"bottom_solid_layers\" value=\"6\"/>",
           "<metadata type=\"object\" key=\"layer_height\" value=\"0.15\"/>",
           "<metadata type=\"object\" key=\"extrusion_width\" value=\"0.5\"/>",
           "<metadata type=\"object\" key=\"perimeter_extrusion_width\" value=\"0.5\"/>",
           "<volume firstid=\"0\" lastid=\"11\">",  // 12 triangles
           "<metadata type=\"volume\" key=\"volume_type\" value=\"ModelPart\"/>"}) {
    EXPECT_NE(config.find(want), std::string::npos) << want;
  }
}

TEST(ThreeMf, DefaultSettingsAreSolid) {
  const std::string config = prusaModelConfig(12, PrintSettings());
  EXPECT_NE(config.find("key=\"fill_density\" value=\"100%\""), std::string::npos);
  EXPECT_NE(config.find("key=\"fill_pattern\" value=\"rectilinear\""), std::string::npos);
}

TEST(PrintSettings, DensityTextAndValidation) {
  PrintSettings s;
  std::string err;
  EXPECT_TRUE(s.IsValid(&err)) << err;
  EXPECT_EQ(s.fillDensityPercent(), "100%");
  s.infill_fraction = 0.125;
  EXPECT_EQ(s.fillDensityPercent(), "12.5%");
  s.fill_pattern = "stars";
  EXPECT_TRUE(s.IsValid(&err)) << err;
  s.infill_fraction = 1.0;  // PrusaSlicer refuses stars at 100%
  EXPECT_FALSE(s.IsValid(&err));
  EXPECT_NE(err.find("stars"), std::string::npos);
  s = PrintSettings();
  s.fill_pattern = "zigzag";
  EXPECT_FALSE(s.IsValid(&err));
  s = PrintSettings();
  s.infill_fraction = 1.5;
  EXPECT_FALSE(s.IsValid(&err));
  s = PrintSettings();
  s.extrusion_width_mm = 0.0;
  EXPECT_FALSE(s.IsValid(&err));
  s = PrintSettings();
  s.layer_height_mm = -0.2;
  EXPECT_FALSE(s.IsValid(&err));
  s = PrintSettings();
  s.perimeters = -1;
  EXPECT_FALSE(s.IsValid(&err));
  EXPECT_THROW(prusaModelConfig(12, s), Error);
}

}  // namespace
}  // namespace sfcarve
