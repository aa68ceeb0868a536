// Interoperability with an independent 3DGS reader: @playcanvas/splat-transform (npm, version
// pinned in scripts/splat_transform_check.sh, path given by ctest in SPLATSIM_SPLAT_TRANSFORM)
// converts .ply files written by splatsim to CSV, and every value must be the one we wrote.
//
// What the tool writes (splat-transform 2.7.1, `splat-transform -q -w in.ply out.csv`): a header
// line with the PLY vertex property names in file order, then one line per Gaussian in file
// order, each value the float32 from the file printed by JavaScript's Number-to-string (the
// shortest decimal that reads back as the same double, so the float32 exactly). It converts
// nothing: positions as stored (no PLY -> engine axis flip, which it only applies on actions),
// opacity as the logit, scale as log(sigma), rotation (rot_0..3 = w x y z) not normalised, f_dc
// and f_rest (channel-major) as stored, extras carried through. JavaScript prints -0 as "0",
// NaN as "NaN" and infinities as "Infinity"/"-Infinity". So the comparison below is exact
// (equal as doubles; -0 equals 0, NaN matches NaN), i.e. well within float precision.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "io/gaussian_cloud.hpp"
#include "io/ply_gaussians.hpp"
#include "scene/scene.hpp"
#include "world/run.hpp"

namespace fs = std::filesystem;
using splatsim::GaussianCloud;

namespace {

const std::string kShared = SPLATSIM_SHARED_DIR;

bool in_ci() {
  const char* ci = std::getenv("CI");
  if (!ci || !*ci) return false;
  const std::string v = ci;
  return v != "0" && v != "false" && v != "False" && v != "FALSE";
}

std::string quote(const std::string& s) {  // for /bin/sh
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t b = 0;
  for (;;) {
    const std::size_t e = line.find(',', b);
    out.push_back(line.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) return out;
    b = e + 1;
  }
}

// Fails the current test (fatal) on anything that is not a clean numeric CSV.
void read_csv(const std::string& path, Csv& csv) {
  std::ifstream in(path);
  ASSERT_TRUE(in) << "cannot open " << path;
  std::string line;
  ASSERT_TRUE(std::getline(in, line)) << path << " is empty";
  csv.header = split(line);
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    const std::vector<std::string> tok = split(line);
    ASSERT_EQ(tok.size(), csv.header.size()) << path << " line " << line_no;
    std::vector<double> row(tok.size());
    for (std::size_t j = 0; j < tok.size(); ++j) {
      char* end = nullptr;
      row[j] = std::strtod(tok[j].c_str(), &end);  // also reads NaN, Infinity, -Infinity
      ASSERT_TRUE(!tok[j].empty() && end == tok[j].c_str() + tok[j].size())
          << path << " line " << line_no << " column " << csv.header[j] << ": '" << tok[j] << "' is not a number";
    }
    csv.rows.push_back(std::move(row));
  }
}

// One PLY property of the cloud: its name and where its values are.
struct Column {
  std::string name;
  const float* data;
  std::size_t stride;
};

// The properties in the order write_gaussian_ply writes them.
std::vector<Column> columns_of(const GaussianCloud& c) {
  std::vector<Column> cols;
  const char* xyz[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) cols.push_back({xyz[k], c.xyz.data() + k, 3});
  const char* nrm[3] = {"nx", "ny", "nz"};
  if (c.has_normals)
    for (int k = 0; k < 3; ++k) cols.push_back({nrm[k], c.normal.data() + k, 3});
  for (int k = 0; k < 3; ++k) cols.push_back({"f_dc_" + std::to_string(k), c.f_dc.data() + k, 3});
  const std::size_t K = std::size_t(c.rest_per_gaussian());
  for (std::size_t k = 0; k < K; ++k) cols.push_back({"f_rest_" + std::to_string(k), c.f_rest.data() + k, K});
  cols.push_back({"opacity", c.opacity.data(), 1});
  for (int k = 0; k < 3; ++k) cols.push_back({"scale_" + std::to_string(k), c.scale.data() + k, 3});
  for (int k = 0; k < 4; ++k) cols.push_back({"rot_" + std::to_string(k), c.rot.data() + k, 4});
  for (const auto& e : c.extras) cols.push_back({e.name, e.values.data(), 1});
  return cols;
}

class SplatTransformInterop : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* env = std::getenv("SPLATSIM_SPLAT_TRANSFORM");
    tool_ = env ? env : "";
    if (tool_.empty() || ::access(tool_.c_str(), X_OK) != 0) {
      const std::string why = "splat-transform not found (SPLATSIM_SPLAT_TRANSFORM='" + tool_ +
                              "'); install it with scripts/splat_transform_check.sh";
      if (in_ci()) FAIL() << why;
      GTEST_SKIP() << why << " (a failure when CI is set)";
    }
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("splatsim_test_interop_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    if (!dir_.empty()) fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  // Converts `ply` to CSV with splat-transform and reads it back.
  void convert(const std::string& ply, Csv& csv) {
    const std::string out = ply + ".csv", log = ply + ".log";
    const std::string cmd = quote(tool_) + " -q -w " + quote(ply) + " " + quote(out) + " >" + quote(log) + " 2>&1";
    const int rc = std::system(cmd.c_str());
    ASSERT_EQ(rc, 0) << cmd << "\n" << slurp(log);
    read_csv(out, csv);
  }

  // Every value of every Gaussian in the CSV is exactly the one in `c`.
  static void expect_same(const GaussianCloud& c, const Csv& csv) {
    const std::vector<Column> cols = columns_of(c);
    std::vector<std::string> names;
    for (const Column& col : cols) names.push_back(col.name);
    ASSERT_EQ(csv.header, names) << "the CSV's columns are not the properties we wrote, in order";
    ASSERT_EQ(csv.rows.size(), c.count);
    std::size_t bad = 0, checked = 0;
    for (std::size_t i = 0; i < c.count; ++i)
      for (std::size_t j = 0; j < cols.size(); ++j) {
        const float ours = cols[j].data[i * cols[j].stride];
        const double theirs = csv.rows[i][j];
        ++checked;
        if (std::isnan(ours) ? std::isnan(theirs) : theirs == double(ours)) continue;
        if (++bad <= 10)
          ADD_FAILURE() << "Gaussian " << i << " " << cols[j].name << ": wrote " << std::hexfloat << ours
                        << ", splat-transform read " << theirs << std::defaultfloat;
      }
    EXPECT_EQ(bad, 0u) << "of " << checked << " values";
    EXPECT_EQ(checked, c.count * cols.size());
  }

  std::string tool_;
  fs::path dir_;
};

// A cloud with known values: wide exponents, subnormals, extremes, signed zeros, NaN and
// infinities, quaternions far from unit length (zero included), logit/log values of any size.
GaussianCloud synthetic(int degree, bool normals, std::size_t n, unsigned seed) {
  GaussianCloud c;
  c.sh_degree = degree;
  c.has_normals = normals;
  c.extras = {{"segment_id", {}}, {"confidence", {}}};
  c.resize(n);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> mant(-1.0f, 1.0f);
  std::uniform_int_distribution<int> expo(-40, 40);
  const float specials[] = {0.0f,
                            -0.0f,
                            1.0f,
                            -1.0f,
                            1.0f / 3.0f,
                            float(M_PI),
                            std::numeric_limits<float>::min(),
                            std::numeric_limits<float>::denorm_min(),
                            -std::numeric_limits<float>::denorm_min(),
                            std::numeric_limits<float>::max(),
                            -std::numeric_limits<float>::max(),
                            std::numeric_limits<float>::epsilon(),
                            1.0f + std::numeric_limits<float>::epsilon(),
                            16777217.0f,
                            0.1f,
                            std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(),
                            std::numeric_limits<float>::quiet_NaN()};
  const std::size_t n_special = sizeof specials / sizeof specials[0];
  std::size_t row = 0, col = 0;
  // The first n_special rows: specials[(row + column) % n_special], so every special value
  // appears in every column; after them random floats with exponents -40..40.
  auto value = [&]() -> float {
    const std::size_t j = col++;
    if (row < n_special) return specials[(row + j) % n_special];
    return std::ldexp(mant(rng), expo(rng));
  };
  for (std::size_t i = 0; i < n; ++i) {
    row = i;
    col = 0;
    for (int a = 0; a < 3; ++a) c.xyz[3 * i + a] = value();
    for (int a = 0; a < 3; ++a) c.normal[3 * i + a] = normals ? value() : 0.0f;
    for (int a = 0; a < 3; ++a) c.f_dc[3 * i + a] = value();
    const std::size_t K = std::size_t(c.rest_per_gaussian());
    for (std::size_t r = 0; r < K; ++r) c.f_rest[i * K + r] = value();
    c.opacity[i] = value();
    for (int a = 0; a < 3; ++a) c.scale[3 * i + a] = value();
    for (int a = 0; a < 4; ++a) c.rot[4 * i + a] = value();
    for (auto& e : c.extras) e.values[i] = value();
  }
  // Rotations a reader might be tempted to normalise.
  const float quats[][4] = {{2, 0, 0, 0}, {0, 0, 0, 0}, {0.1f, 0.2f, 0.3f, 0.4f}, {-1, 0, 0, 0}, {0, 0, 0, -3}};
  for (std::size_t q = 0; q < 5 && n_special + q < n; ++q)
    for (int a = 0; a < 4; ++a) c.rot[4 * (n_special + q) + a] = quats[q][a];
  return c;
}

const char* kScene = R"(
[simulation]
duration = 0.1
fps = 10
max_dt = 1e-3
[domain]
min = [0, 0, 0]
max = [0.5, 0.5, 0.5]
boundary = "sticky"
[mpm]
cell_size = 0.025
[output]
every = 1
[[object]]
name = "cube"
shape = "box"
center = [0.25, 0.25, 0.12]
size = [0.1, 0.1, 0.1]
velocity = [0.5, 0, -1]
color = [0.2, 0.6, 0.9]
opacity = 0.8
[object.material]
density = 800
youngs_modulus = 3e4
poisson_ratio = 0.35
)";

}  // namespace

// A frame of `splatsim run` (deformed covariances, SH degree 3, normals) as written.
TEST_F(SplatTransformInterop, ExportedFrameReadsTheSame) {
  const splatsim::Scene scene = splatsim::parse_scene(kScene, "interop.toml");
  splatsim::RunOptions opt;
  opt.out_dir = file("run");
  const splatsim::RunResult r = splatsim::run_scene(scene, opt);
  ASSERT_EQ(r.frames_written, 2);
  const std::string frame = file("run/ply/frame_00001.ply");
  const GaussianCloud c = splatsim::read_gaussian_ply(frame);
  ASSERT_EQ(c.count, r.particles);
  ASSERT_GT(c.count, 100u);
  EXPECT_EQ(c.sh_degree, 3);
  Csv csv;
  ASSERT_NO_FATAL_FAILURE(convert(frame, csv));
  expect_same(c, csv);
}

// The real trained files, written back by write_gaussian_ply: fruit (degree 3, normals, an
// extra 'transform' property) and donut (degree 0, no normals).
TEST_F(SplatTransformInterop, RealSplatsWrittenBySplatsimReadTheSame) {
  for (const char* name : {"supersplat_fruit_drops_minimal", "gshairlod_donut_fused"}) {
    SCOPED_TRACE(name);
    const GaussianCloud c = splatsim::read_gaussian_ply(kShared + "/data/gs/" + name + ".ply");
    ASSERT_GT(c.count, 1000u);
    const std::string ply = file(std::string(name) + ".ply");
    splatsim::write_gaussian_ply(ply, c);
    Csv csv;
    ASSERT_NO_FATAL_FAILURE(convert(ply, csv));
    expect_same(c, csv);
  }
}

// Known values for every SH degree, with and without normals, with extras.
TEST_F(SplatTransformInterop, SyntheticCloudsReadTheSame) {
  for (int degree = 0; degree <= 3; ++degree)
    for (bool normals : {true, false}) {
      SCOPED_TRACE("degree " + std::to_string(degree) + (normals ? " with" : " without") + " normals");
      const GaussianCloud c = synthetic(degree, normals, 300, 17u + unsigned(degree) * 2 + unsigned(normals));
      const std::string ply = file("synthetic_" + std::to_string(degree) + (normals ? "_n" : "") + ".ply");
      splatsim::write_gaussian_ply(ply, c);
      Csv csv;
      ASSERT_NO_FATAL_FAILURE(convert(ply, csv));
      expect_same(c, csv);
    }
}
