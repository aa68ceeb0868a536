// Gaussian .ply reading and writing: bit-exact round trips, the two real trained files in
// ../shared/data/gs, ascii and big-endian input, and malformed files (precise InputErrors, no
// crash, no huge allocation).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "io/gaussian_cloud.hpp"
#include "io/ply_gaussians.hpp"
#include "io/ply_info.hpp"

namespace fs = std::filesystem;
using splatsim::GaussianCloud;
using splatsim::InputError;

namespace {

const std::string kFruit = std::string(SPLATSIM_SHARED_DIR) + "/data/gs/supersplat_fruit_drops_minimal.ply";
const std::string kDonut = std::string(SPLATSIM_SHARED_DIR) + "/data/gs/gshairlod_donut_fused.ply";

class PlyIo : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("splatsim_test_ply_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

// The read must throw InputError naming the path and containing `what`.
void expect_input_error(const std::string& path, const std::string& what) {
  try {
    splatsim::read_gaussian_ply(path);
    ADD_FAILURE() << "no InputError for " << path << " (expected '" << what << "')";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << "message '" << msg << "' lacks '" << what << "'";
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type for " << path << ": " << e.what();
  }
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

void expect_identical(const GaussianCloud& a, const GaussianCloud& b) {
  EXPECT_EQ(a.count, b.count);
  EXPECT_EQ(a.sh_degree, b.sh_degree);
  EXPECT_EQ(a.has_normals, b.has_normals);
  EXPECT_TRUE(same_bits(a.xyz, b.xyz));
  if (a.has_normals) EXPECT_TRUE(same_bits(a.normal, b.normal));
  EXPECT_TRUE(same_bits(a.f_dc, b.f_dc));
  EXPECT_TRUE(same_bits(a.f_rest, b.f_rest));
  EXPECT_TRUE(same_bits(a.opacity, b.opacity));
  EXPECT_TRUE(same_bits(a.scale, b.scale));
  EXPECT_TRUE(same_bits(a.rot, b.rot));
  ASSERT_EQ(a.extras.size(), b.extras.size());
  for (std::size_t i = 0; i < a.extras.size(); ++i) {
    EXPECT_EQ(a.extras[i].name, b.extras[i].name);
    EXPECT_TRUE(same_bits(a.extras[i].values, b.extras[i].values)) << a.extras[i].name;
  }
}

GaussianCloud random_cloud(std::size_t n, int degree, bool normals, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  GaussianCloud c;
  c.sh_degree = degree;
  c.has_normals = normals;
  c.extras.push_back({"transform", {}});
  c.resize(n);
  for (auto* v : {&c.xyz, &c.normal, &c.f_dc, &c.f_rest, &c.opacity, &c.scale, &c.rot, &c.extras[0].values})
    for (float& x : *v) x = g(rng);
  return c;
}

// 4 significant digits: half a unit in the 4th digit of the reference.
void expect_4sig(double v, double ref, const char* what) {
  const double unit = std::pow(10.0, std::floor(std::log10(std::fabs(ref))) - 3);
  EXPECT_NEAR(v, ref, 0.5 * unit + 1e-12) << what;
}

// Helpers to build PLY files byte by byte.
template <class T>
void put(std::string& s, T v, bool big_endian) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  s.append(reinterpret_cast<const char*>(b), sizeof(T));
}

std::string minimal_header(std::size_t n, const std::string& format = "binary_little_endian") {
  std::ostringstream h;
  h << "ply\nformat " << format << " 1.0\nelement vertex " << n << "\n";
  for (const char* p : {"x", "y", "z", "opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"})
    h << "property float " << p << "\n";
  h << "end_header\n";
  return h.str();
}

std::string minimal_file(std::size_t n) {
  std::string s = minimal_header(n);
  for (std::size_t i = 0; i < n * 11; ++i) put<float>(s, float(i) * 0.25f, false);
  return s;
}

}  // namespace

TEST_F(PlyIo, ResizeSizesEveryArray) {
  GaussianCloud c;
  c.sh_degree = 2;
  c.has_normals = false;
  c.extras.push_back({"a", {}});
  c.resize(5);
  EXPECT_EQ(c.count, 5u);
  EXPECT_EQ(c.xyz.size(), 15u);
  EXPECT_EQ(c.normal.size(), 15u);
  EXPECT_EQ(c.f_dc.size(), 15u);
  EXPECT_EQ(c.f_rest.size(), 5u * 24);
  EXPECT_EQ(c.opacity.size(), 5u);
  EXPECT_EQ(c.scale.size(), 15u);
  EXPECT_EQ(c.rot.size(), 20u);
  EXPECT_EQ(c.extras[0].values.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(c.rot[4 * i], 1.0f);
    EXPECT_EQ(c.rot[4 * i + 1], 0.0f);
  }
  c.xyz[0] = 7.0f;
  c.resize(8);
  EXPECT_EQ(c.xyz[0], 7.0f);
  EXPECT_EQ(c.rot[4 * 7], 1.0f);
  c.resize(2);
  EXPECT_EQ(c.rot.size(), 8u);
}

TEST_F(PlyIo, RandomCloudRoundTripIsBitIdentical) {
  GaussianCloud c = random_cloud(1000, 3, true, 42);
  // Special values must survive bit for bit.
  c.extras[0].values[0] = std::numeric_limits<float>::quiet_NaN();
  c.extras[0].values[1] = -std::numeric_limits<float>::infinity();
  c.xyz[0] = -0.0f;
  c.opacity[3] = std::numeric_limits<float>::denorm_min();
  c.rot[4] = 2.7f;  // not normalised: kept as is
  const std::string p = file("random.ply");
  splatsim::write_gaussian_ply(p, c);
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  EXPECT_EQ(fs::file_size(p), slurp(p).find("end_header\n") + 11 + 1000u * (3 + 3 + 3 + 45 + 1 + 3 + 4 + 1) * 4);
  const GaussianCloud r = splatsim::read_gaussian_ply(p);
  expect_identical(c, r);
  EXPECT_EQ(r.extras[0].name, "transform");
  EXPECT_TRUE(std::isnan(r.extras[0].values[0]));

  // Every degree, with and without normals, without extras.
  for (int deg = 0; deg <= 3; ++deg)
    for (bool nrm : {false, true}) {
      GaussianCloud d = random_cloud(37, deg, nrm, 100 + deg);
      d.extras.clear();
      splatsim::write_gaussian_ply(p, d);  // overwrites
      const GaussianCloud e = splatsim::read_gaussian_ply(p);
      SCOPED_TRACE("degree " + std::to_string(deg) + (nrm ? " normals" : ""));
      expect_identical(d, e);
    }
  // An empty cloud is a valid file.
  GaussianCloud empty;
  empty.resize(0);
  splatsim::write_gaussian_ply(p, empty);
  EXPECT_EQ(splatsim::read_gaussian_ply(p).count, 0u);
}

TEST_F(PlyIo, RealFilesLoadWithDocumentedShape) {
  const GaussianCloud fruit = splatsim::read_gaussian_ply(kFruit);
  EXPECT_EQ(fruit.count, 4721u);
  EXPECT_EQ(fruit.sh_degree, 3);
  EXPECT_TRUE(fruit.has_normals);
  ASSERT_EQ(fruit.extras.size(), 1u);
  EXPECT_EQ(fruit.extras[0].name, "transform");
  EXPECT_EQ(fruit.f_rest.size(), 4721u * 45);
  const splatsim::PlyInfo fi = splatsim::ply_info(fruit);
  expect_4sig(fi.bbox_min[0], 0.4861, "fruit x min");
  expect_4sig(fi.bbox_max[0], 1.002, "fruit x max");
  expect_4sig(fi.bbox_min[1], -0.01157, "fruit y min");
  expect_4sig(fi.bbox_max[1], 0.2497, "fruit y max");
  expect_4sig(fi.bbox_min[2], -2.249, "fruit z min");
  expect_4sig(fi.bbox_max[2], -2.020, "fruit z max");
  for (float n : fruit.normal) EXPECT_EQ(n, 0.0f);  // trained files have zero normals

  const GaussianCloud donut = splatsim::read_gaussian_ply(kDonut);
  EXPECT_EQ(donut.count, 45624u);
  EXPECT_EQ(donut.sh_degree, 0);
  EXPECT_FALSE(donut.has_normals);
  EXPECT_TRUE(donut.extras.empty());
  EXPECT_TRUE(donut.f_rest.empty());
  const splatsim::PlyInfo di = splatsim::ply_info(donut);
  expect_4sig(di.bbox_min[0], -0.1032, "donut x min");
  expect_4sig(di.bbox_max[0], 0.1053, "donut x max");
  expect_4sig(di.bbox_min[1], -0.09763, "donut y min");
  expect_4sig(di.bbox_max[1], 0.1095, "donut y max");
  expect_4sig(di.bbox_min[2], -0.009067, "donut z min");
  expect_4sig(di.bbox_max[2], 0.0862, "donut z max");

  // Trained-file value ranges (README): opacity logit about -6.5 .. 8.9, exp(scale) 2e-5 .. 0.25,
  // quaternions not normalised (|q| 0.6 .. 2.7) -- the reader keeps them as stored.
  double qmin = 1e9, qmax = 0, lo_min = 1e9, lo_max = -1e9;
  for (const GaussianCloud* c : {&fruit, &donut}) {
    for (std::size_t i = 0; i < c->count; ++i) {
      const float* q = &c->rot[4 * i];
      const double n = std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2] + double(q[3]) * q[3]);
      qmin = std::min(qmin, n);
      qmax = std::max(qmax, n);
      lo_min = std::min(lo_min, double(c->opacity[i]));
      lo_max = std::max(lo_max, double(c->opacity[i]));
    }
  }
  EXPECT_LT(qmin, 0.7);
  EXPECT_GT(qmax, 2.5);
  EXPECT_LT(lo_min, -6.0);
  EXPECT_GT(lo_max, 8.5);
  EXPECT_GT(std::min(fi.scale_min, di.scale_min), 1e-5);
  EXPECT_LT(std::min(fi.scale_min, di.scale_min), 3e-5);
  EXPECT_GT(std::max(fi.scale_max, di.scale_max), 0.2);
  EXPECT_LT(std::max(fi.scale_max, di.scale_max), 0.3);
  EXPECT_GE(fi.opacity_min, 0.0);
  EXPECT_LE(fi.opacity_max, 1.0);
  EXPECT_EQ(fi.nonfinite + di.nonfinite, 0u);
}

TEST_F(PlyIo, RealFilesReadWriteReadIsIdentical) {
  for (const std::string& src : {kFruit, kDonut}) {
    SCOPED_TRACE(src);
    const GaussianCloud a = splatsim::read_gaussian_ply(src);
    const std::string p = file("copy.ply");
    splatsim::write_gaussian_ply(p, a);
    const GaussianCloud b = splatsim::read_gaussian_ply(p);
    expect_identical(a, b);
    // Both files are plain INRIA layout, so the writer reproduces them byte for byte.
    EXPECT_TRUE(slurp(p) == slurp(src));
  }
}

TEST_F(PlyIo, PlyInfoTextAndJson) {
  const splatsim::PlyInfo di = splatsim::ply_info(splatsim::read_gaussian_ply(kDonut));
  const std::string text = splatsim::format_ply_info(di);
  EXPECT_NE(text.find("45624"), std::string::npos) << text;
  EXPECT_NE(text.find("normals:    no"), std::string::npos) << text;
  EXPECT_NE(text.find("extras:     none"), std::string::npos) << text;
  const nlohmann::json j = nlohmann::json::parse(splatsim::ply_info_json(di));
  EXPECT_EQ(j["count"].get<std::size_t>(), 45624u);
  EXPECT_EQ(j["sh_degree"].get<int>(), 0);
  EXPECT_FALSE(j["has_normals"].get<bool>());
  EXPECT_TRUE(j["extras"].is_array() && j["extras"].empty());
  EXPECT_NEAR(j["bbox"]["min"][0].get<double>(), -0.1032, 5e-5);
  EXPECT_NEAR(j["bbox"]["max"][2].get<double>(), 0.0862, 5e-5);
  EXPECT_GT(j["opacity"]["max"].get<double>(), j["opacity"]["min"].get<double>());
  EXPECT_GT(j["scale"]["max"].get<double>(), j["scale"]["min"].get<double>());

  const splatsim::PlyInfo fi = splatsim::ply_info(splatsim::read_gaussian_ply(kFruit));
  const nlohmann::json jf = nlohmann::json::parse(splatsim::ply_info_json(fi));
  EXPECT_EQ(jf["extras"], nlohmann::json::array({"transform"}));
  EXPECT_TRUE(jf["has_normals"].get<bool>());
  EXPECT_EQ(jf["sh_degree"].get<int>(), 3);
  EXPECT_NE(splatsim::format_ply_info(fi).find("extras:     transform"), std::string::npos);

  GaussianCloud empty;
  empty.resize(0);
  const nlohmann::json je = nlohmann::json::parse(splatsim::ply_info_json(splatsim::ply_info(empty)));
  EXPECT_TRUE(je["bbox"]["min"][0].is_null());
  EXPECT_NE(splatsim::format_ply_info(splatsim::ply_info(empty)).find("n/a"), std::string::npos);
}

TEST_F(PlyIo, TruncatedFiles) {
  const std::string donut = slurp(kDonut);
  ASSERT_EQ(donut.size(), 2555305u);
  // Payload cut short by 100 bytes.
  const std::string p = file("short.ply");
  spit(p, donut.substr(0, donut.size() - 100));
  expect_input_error(p, "expected 2554944 bytes of vertex data (45624 vertices x 56 bytes), file has 2554844");
  // Header cut in the middle.
  spit(p, donut.substr(0, 200));
  expect_input_error(p, "truncated header");
  // Header only.
  spit(p, donut.substr(0, 361));
  expect_input_error(p, "file has 0");
  // Empty and tiny files.
  spit(p, "");
  expect_input_error(p, "not a PLY file");
  spit(p, "ply");
  expect_input_error(p, "truncated header");
  spit(p, "PK\x03\x04 this is a zip");
  expect_input_error(p, "not a PLY file");
  expect_input_error(file("does_not_exist.ply"), "no such file");
  expect_input_error(dir_.string(), "not a regular file");
}

TEST_F(PlyIo, WrongCounts) {
  std::string donut = slurp(kDonut);
  const std::string p = file("count.ply");
  // One vertex more than the payload holds (same header length).
  std::string s = donut;
  s.replace(s.find("element vertex 45624"), 20, "element vertex 45625");
  spit(p, s);
  expect_input_error(p, "expected 2555000 bytes of vertex data (45625 vertices x 56 bytes), file has 2554944");
  // Absurd counts are refused before anything is allocated.
  for (const char* count : {"99999999999999999", "18446744073709551615", "4000000000"}) {
    s = donut;
    s.replace(s.find("element vertex 45624"), 20, std::string("element vertex ") + count);
    spit(p, s);
    expect_input_error(p, "bytes of vertex data");
  }
  // Not a number / negative / overflowing u64.
  for (const char* count : {"-5", "12x", "18446744073709551616", ""}) {
    s = donut;
    s.replace(s.find("element vertex 45624"), 20, std::string("element vertex ") + count);
    spit(p, s);
    expect_input_error(p, "header line 3");
  }
  // Fewer vertices than the payload holds: the first ones are read, the rest ignored.
  s = donut;
  s.replace(s.find("element vertex 45624"), 20, "element vertex 45623");
  spit(p, s);
  const GaussianCloud c = splatsim::read_gaussian_ply(p);
  EXPECT_EQ(c.count, 45623u);
  const GaussianCloud full = splatsim::read_gaussian_ply(kDonut);
  EXPECT_EQ(std::memcmp(c.xyz.data(), full.xyz.data(), c.xyz.size() * 4), 0);
}

TEST_F(PlyIo, MissingAndMalformedProperties) {
  const std::string donut = slurp(kDonut);
  const std::string p = file("props.ply");
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string s = donut;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    s.replace(at, from.size(), to);
    spit(p, s);
  };
  edit("property float rot_0\n", "property float rot_x\n");
  expect_input_error(p, "lacks required property rot_0");
  edit("property float x\n", "property float q\n");
  expect_input_error(p, "lacks required property x");
  edit("property float scale_2\n", "property float sc_le2\n");
  expect_input_error(p, "lacks required property scale_2");
  edit("property float y\n", "property float x\n");
  expect_input_error(p, "duplicate property 'x'");
  edit("property float rot_3\n", "property bogus rot_3\n");
  expect_input_error(p, "unknown property type 'bogus'");
  edit("format binary_little_endian 1.0", "format binary_middle_endian 1.0");
  expect_input_error(p, "unsupported format 'binary_middle_endian'");
  edit("element vertex 45624\n", "element vertices 45624\n");
  expect_input_error(p, "no 'element vertex'");
  edit("format binary_little_endian 1.0\n", "");
  expect_input_error(p, "no format line");
  edit("end_header\n", "end_headr\n");
  expect_input_error(p, "unknown header keyword 'end_headr'");

  // A list property in the vertex element.
  std::string s = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty list uchar int idx\nend_header\n1 0\n";
  spit(p, s);
  expect_input_error(p, "vertex property 'idx' is a list; list properties are not supported");
  // An element with a list property before the vertex element.
  s = "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int vertex_indices\n" +
      minimal_header(1).substr(std::string("ply\nformat binary_little_endian 1.0\n").size());
  s += std::string(1 + 12, '\0') + std::string(44, '\0');
  spit(p, s);
  expect_input_error(p, "element 'face' before the vertex element has list properties");

  // A bad number of SH coefficients.
  s = minimal_header(1);
  std::string rest;
  for (int k = 0; k < 10; ++k) rest += "property float f_rest_" + std::to_string(k) + "\n";
  s.replace(s.find("end_header"), 0, rest);
  s += std::string(21 * 4, '\0');
  spit(p, s);
  expect_input_error(p, "10 f_rest_* properties; expected 0, 9, 24 or 45");
  // Nine of them, but not 0..8.
  s = minimal_header(1);
  rest.clear();
  for (int k = 1; k <= 9; ++k) rest += "property float f_rest_" + std::to_string(k) + "\n";
  s.replace(s.find("end_header"), 0, rest);
  s += std::string(20 * 4, '\0');
  spit(p, s);
  expect_input_error(p, "missing f_rest_0");
  // Only some normals.
  s = minimal_header(1);
  s.replace(s.find("end_header"), 0, "property float nx\n");
  s += std::string(12 * 4, '\0');
  spit(p, s);
  expect_input_error(p, "only some of nx, ny, nz");
}

TEST_F(PlyIo, OptionalPropertiesDefaultAndExtrasKeepOrder) {
  // No f_dc, no opacity, two extras of other types around the standard ones, a preceding
  // fixed-size element (skipped) and a trailing list element (ignored).
  std::string s =
      "ply\nformat binary_little_endian 1.0\ncomment made by hand\nelement camera 2\nproperty double fx\nproperty uchar id\n"
      "element vertex 2\nproperty uchar label\nproperty float x\nproperty float y\nproperty float z\n"
      "property float scale_0\nproperty float scale_1\nproperty float scale_2\nproperty float rot_0\nproperty float rot_1\n"
      "property float rot_2\nproperty float rot_3\nproperty short f_dc_3\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (int c = 0; c < 2; ++c) { put<double>(s, 500.0 + c, false); put<std::uint8_t>(s, 9, false); }
  for (int i = 0; i < 2; ++i) {
    put<std::uint8_t>(s, std::uint8_t(200 + i), false);
    for (int k = 0; k < 10; ++k) put<float>(s, float(10 * i + k), false);
    put<std::int16_t>(s, std::int16_t(-300 - i), false);
  }
  s += std::string("\x03\x00\x00\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00", 13);
  const std::string p = file("optional.ply");
  spit(p, s);
  const GaussianCloud c = splatsim::read_gaussian_ply(p);
  ASSERT_EQ(c.count, 2u);
  EXPECT_EQ(c.sh_degree, 0);
  EXPECT_FALSE(c.has_normals);
  ASSERT_EQ(c.extras.size(), 2u);
  EXPECT_EQ(c.extras[0].name, "label");
  EXPECT_EQ(c.extras[1].name, "f_dc_3");
  EXPECT_EQ(c.extras[0].values, (std::vector<float>{200.0f, 201.0f}));
  EXPECT_EQ(c.extras[1].values, (std::vector<float>{-300.0f, -301.0f}));
  EXPECT_EQ(c.f_dc, std::vector<float>(6, 0.0f));
  EXPECT_EQ(c.opacity, std::vector<float>(2, 0.0f));
  EXPECT_EQ(c.xyz, (std::vector<float>{0, 1, 2, 10, 11, 12}));
  EXPECT_EQ(c.scale, (std::vector<float>{3, 4, 5, 13, 14, 15}));
  EXPECT_EQ(c.rot, (std::vector<float>{6, 7, 8, 9, 16, 17, 18, 19}));
}

TEST_F(PlyIo, AsciiFile) {
  // Degree 1 (9 f_rest, listed out of order), mixed types, comments, CRLF line endings,
  // irregular spacing, a preceding element, and special values.
  std::ostringstream h;
  h << "ply\r\nformat ascii 1.0\r\ncomment hand-written\r\nelement info 1\r\nproperty int version\r\n"
    << "element vertex 3\r\nproperty double x\r\nproperty float y\r\nproperty float z\r\n"
    << "property uchar f_dc_0\r\nproperty char f_dc_1\r\nproperty int f_dc_2\r\n";
  for (int k = 8; k >= 0; --k) h << "property float f_rest_" << k << "\r\n";
  h << "property float opacity\r\nproperty float scale_0\r\nproperty float scale_1\r\nproperty float scale_2\r\n"
    << "property float rot_0\r\nproperty float rot_1\r\nproperty float rot_2\r\nproperty float rot_3\r\n"
    << "property ushort tag\r\nend_header\r\n";
  h << "7\r\n";
  h << "0.1 -2.5e-3 +3   255 -128 100000   8 7 6 5 4 3 2 1 0   -1.5  -4.6 -4.7 -4.8  1.3 0 0 0  65535\r\n";
  h << "1e-45 1.17549435e-38 nan  0 0 0   0 0 0 0 0 0 0 0 0   inf  0 0 0  0.6 0.1 0.2 0.3  0\r\n";
  h << "-0 0.333333343 3.4028235e38\t1 2 3  1 1 1 1 1 1 1 1 1  0   -1 -1 -1   2.7 0 0 0 1";  // no final newline
  const std::string p = file("ascii.ply");
  spit(p, h.str());
  const GaussianCloud c = splatsim::read_gaussian_ply(p);
  ASSERT_EQ(c.count, 3u);
  EXPECT_EQ(c.sh_degree, 1);
  EXPECT_FALSE(c.has_normals);
  ASSERT_EQ(c.extras.size(), 1u);
  EXPECT_EQ(c.extras[0].name, "tag");
  EXPECT_EQ(c.extras[0].values, (std::vector<float>{65535.0f, 0.0f, 1.0f}));
  EXPECT_EQ(c.xyz[0], float(0.1));  // double -> float
  EXPECT_EQ(c.xyz[1], -2.5e-3f);
  EXPECT_EQ(c.xyz[2], 3.0f);
  EXPECT_EQ(c.f_dc[0], 255.0f);
  EXPECT_EQ(c.f_dc[1], -128.0f);
  EXPECT_EQ(c.f_dc[2], 100000.0f);
  for (int k = 0; k < 9; ++k) EXPECT_EQ(c.f_rest[k], float(k)) << k;  // f_rest_k in slot k
  EXPECT_EQ(c.opacity[0], -1.5f);
  EXPECT_EQ(c.scale[0], -4.6f);
  EXPECT_EQ(c.scale[2], -4.8f);
  EXPECT_EQ(c.rot[0], 1.3f);  // not normalised
  EXPECT_EQ(c.xyz[3], 1e-45f);  // denormal
  EXPECT_EQ(c.xyz[4], 1.17549435e-38f);
  EXPECT_TRUE(std::isnan(c.xyz[5]));
  EXPECT_TRUE(std::isinf(c.opacity[1]));
  EXPECT_EQ(c.rot[4], 0.6f);
  EXPECT_TRUE(std::signbit(c.xyz[6]));
  EXPECT_EQ(c.xyz[7], 0.333333343f);
  EXPECT_EQ(c.xyz[8], 3.4028235e38f);
  EXPECT_EQ(c.rot[8], 2.7f);

  // Malformed ascii data.
  std::string s = minimal_header(2, "ascii") + "1.00 2.00 3.00 4.00 5.00 6.00 7.00 8.00 9.00 10.0 11.0\n1 2 3";
  spit(p, s);
  expect_input_error(p, "truncated ascii data: expected 2 vertices, file ends in vertex 1");
  s = minimal_header(1, "ascii") + "1 2 3 4 5 six 7 8 9 10 11\n";
  spit(p, s);
  expect_input_error(p, "bad ascii value 'six' for float property 'scale_1' of vertex 0");
  s = minimal_header(1000000, "ascii") + "1 2 3 4 5 6 7 8 9 10 11\n";
  spit(p, s);
  expect_input_error(p, "1000000 vertices of 11 ascii values need at least");
  s = minimal_header(1, "ascii") + std::string(300, '1') + " 2 3 4 5 6 7 8 9 10 11\n";
  spit(p, s);
  expect_input_error(p, "longer than 256 characters");
  s = minimal_header(1, "ascii");
  s.replace(s.find("property float x\n"), 17, "property uchar x\n");
  s += "256 2 3 4 5 6 7 8 9 10 11\n";
  spit(p, s);
  expect_input_error(p, "bad ascii value '256' for uchar property 'x'");
}

TEST_F(PlyIo, BigEndianFile) {
  // Mixed types, big-endian, with the standard float layout plus a double extra.
  const int n = 50;
  std::ostringstream h;
  h << "ply\nformat binary_big_endian 1.0\nelement vertex " << n << "\n"
    << "property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
    << "property float f_dc_0\nproperty float f_dc_1\nproperty float f_dc_2\n";
  for (int k = 0; k < 24; ++k) h << "property float f_rest_" << k << "\n";
  h << "property double opacity\nproperty float scale_0\nproperty float scale_1\nproperty float scale_2\n"
    << "property short rot_0\nproperty short rot_1\nproperty short rot_2\nproperty short rot_3\n"
    << "property float64 weight\nproperty uint32 id\nend_header\n";
  std::string s = h.str();
  std::mt19937 rng(3);
  std::normal_distribution<float> g;
  std::vector<float> ref_f;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3 + 3 + 3 + 24; ++k) {
      const float v = g(rng);
      ref_f.push_back(v);
      put<float>(s, v, true);
    }
    put<double>(s, 0.5 * i - 3.0, true);
    for (int k = 0; k < 3; ++k) put<float>(s, -5.0f + 0.01f * float(i + k), true);
    for (int k = 0; k < 4; ++k) put<std::int16_t>(s, std::int16_t(1000 * k - 1500 + i), true);
    put<double>(s, 1.0 / (i + 1), true);
    put<std::uint32_t>(s, 4000000000u + std::uint32_t(i) * 64u, true);
  }
  const std::string p = file("be.ply");
  spit(p, s);
  const GaussianCloud c = splatsim::read_gaussian_ply(p);
  ASSERT_EQ(c.count, std::size_t(n));
  EXPECT_EQ(c.sh_degree, 2);
  EXPECT_TRUE(c.has_normals);
  ASSERT_EQ(c.extras.size(), 2u);
  EXPECT_EQ(c.extras[0].name, "weight");
  EXPECT_EQ(c.extras[1].name, "id");
  for (int i = 0; i < n; ++i) {
    const float* r = &ref_f[33 * i];
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(c.xyz[3 * i + k], r[k]);
      EXPECT_EQ(c.normal[3 * i + k], r[3 + k]);
      EXPECT_EQ(c.f_dc[3 * i + k], r[6 + k]);
      EXPECT_EQ(c.scale[3 * i + k], -5.0f + 0.01f * float(i + k));
    }
    for (int k = 0; k < 24; ++k) EXPECT_EQ(c.f_rest[24 * i + k], r[9 + k]);
    EXPECT_EQ(c.opacity[i], float(0.5 * i - 3.0));
    for (int k = 0; k < 4; ++k) EXPECT_EQ(c.rot[4 * i + k], float(1000 * k - 1500 + i));
    EXPECT_EQ(c.extras[0].values[i], float(1.0 / (i + 1)));
    EXPECT_EQ(c.extras[1].values[i], float(4000000000u + std::uint32_t(i) * 64u));
  }
  // Written back it is little-endian float, and reads back to the same values.
  splatsim::write_gaussian_ply(file("le.ply"), c);
  expect_identical(c, splatsim::read_gaussian_ply(file("le.ply")));
  EXPECT_NE(slurp(file("le.ply")).find("format binary_little_endian 1.0\n"), std::string::npos);
}

TEST_F(PlyIo, RandomCorruptionNeverCrashes) {
  // Flip header bytes and cut files at random: every outcome is a cloud or an InputError.
  const std::string base = minimal_file(20);
  const std::size_t header_len = base.find("end_header\n") + 11;
  std::mt19937_64 rng(5);
  const std::string p = file("fuzz.ply");
  int errors = 0, ok = 0;
  const char alphabet[] = "0123456789 \n\rplyx_elementpropertylistfloatuchar-";
  for (int t = 0; t < 600; ++t) {
    std::string s = base;
    const int edits = 1 + int(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % header_len;
      switch (rng() % 3) {
        case 0: s[at] = alphabet[rng() % (sizeof alphabet - 1)]; break;
        case 1: s.erase(at, 1 + rng() % 3); break;
        default: s.insert(at, 1, alphabet[rng() % (sizeof alphabet - 1)]); break;
      }
    }
    if (rng() % 4 == 0) s.resize(rng() % s.size());
    spit(p, s);
    try {
      const GaussianCloud c = splatsim::read_gaussian_ply(p);
      EXPECT_LE(c.count, 20u * 11);  // never more vertices than the bytes allow
      ++ok;
    } catch (const InputError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 100);
  std::printf("corruption: %d rejected, %d read\n", errors, ok);
}

TEST_F(PlyIo, WriterIsAtomicAndValidates) {
  GaussianCloud c = random_cloud(10, 1, false, 9);
  // Missing directory: a resource failure (exit 4), nothing left behind.
  const std::string bad = file("no/such/dir/out.ply");
  EXPECT_THROW(splatsim::write_gaussian_ply(bad, c), splatsim::ResourceError);
  EXPECT_FALSE(fs::exists(bad + ".tmp"));
  // Target is a directory: the rename fails, the temporary is removed.
  fs::create_directories(dir_ / "adir");
  const std::string adir = file("adir");
  EXPECT_THROW(splatsim::write_gaussian_ply(adir, c), splatsim::ResourceError);
  EXPECT_FALSE(fs::exists(adir + ".tmp"));
  EXPECT_TRUE(fs::is_directory(adir));
  // Overwriting an existing file replaces it.
  const std::string p = file("out.ply");
  spit(p, "old contents");
  splatsim::write_gaussian_ply(p, c);
  expect_identical(c, splatsim::read_gaussian_ply(p));
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  // Inconsistent clouds are programming errors, refused before any file is touched.
  GaussianCloud d = c;
  d.rot.pop_back();
  EXPECT_THROW(splatsim::write_gaussian_ply(file("bad1.ply"), d), std::invalid_argument);
  d = c;
  d.extras[0].name = "opacity";
  EXPECT_THROW(splatsim::write_gaussian_ply(file("bad2.ply"), d), std::invalid_argument);
  d = c;
  d.extras[0].name = "two words";
  EXPECT_THROW(splatsim::write_gaussian_ply(file("bad3.ply"), d), std::invalid_argument);
  d = c;
  d.sh_degree = 2;
  EXPECT_THROW(splatsim::write_gaussian_ply(file("bad4.ply"), d), std::invalid_argument);
  for (const char* f : {"bad1.ply", "bad2.ply", "bad3.ply", "bad4.ply"}) {
    EXPECT_FALSE(fs::exists(file(f)));
    EXPECT_FALSE(fs::exists(file(f) + ".tmp"));
  }
}

// A splat file without an opacity property, with bytes after its vertices: it loads (opacity
// 0.5, the trailing bytes ignored) and each oddity is a warning naming the count.
TEST(PlyWarnings, MissingOpacityAndTrailingBytesAreWarnedAbout) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_plywarn_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "no_opacity.ply";
  {
    std::ofstream o(file, std::ios::binary);
    o << "ply\nformat binary_little_endian 1.0\nelement vertex 3\n";
    for (const char* p : {"x", "y", "z", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"})
      o << "property float " << p << "\n";
    o << "end_header\n";
    for (int g = 0; g < 3; ++g) {
      const float v[10] = {0.01f * g, 0, 0, -4, -4, -4, 1, 0, 0, 0};
      o.write(reinterpret_cast<const char*>(v), sizeof v);
    }
    o << "trailing garbage";  // 16 bytes
  }
  std::vector<std::string> warnings;
  const GaussianCloud c = splatsim::read_gaussian_ply(file.string(), &warnings);
  ASSERT_EQ(c.count, 3u);
  EXPECT_EQ(c.opacity[2], 0.0f);  // logit 0: opacity 0.5
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("no opacity property: all 3 Gaussians get opacity 0.5"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("16 bytes after the 3 declared vertices"), std::string::npos) << warnings[1];
  fs::remove_all(dir);
}
