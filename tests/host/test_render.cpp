// The preview rasterizer (src/render/, kernels/render/) against closed forms:
//  - one Gaussian renders as the analytic 2D Gaussian o c exp(-d^T Sigma'^-1 d / 2), Sigma' the
//    EWA projection J W Sigma W^T J^T + 0.3 I: peak and sigma along both image axes within 1 %
//    (on axis, and off axis where J's x/z^2 term stretches it);
//  - two overlapping Gaussians composite front to back: a1 c1 + (1 - a1) a2 c2, and swapping
//    their depths gives the other order's colour;
//  - SH degree 1: the colour seen from two directions is 0.5 + C0 k0 - C1 y k1 + C1 z k2 - C1 x k3;
//  - the trained donut splat covers a known fraction of the frame with a mean colour near the
//    mean f_dc colour; `splatsim render` writes bit-identical PNGs on two runs (2 threads) and with 1 thread.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "io/gaussian_cloud.hpp"
#include "io/ply_gaussians.hpp"
#include "render/camera.hpp"
#include "render/camera_keys.hpp"
#include "render/preview.hpp"
#include "scene/keys.hpp"
#include "scene/scene.hpp"
#include "render/splat_rasterizer.hpp"

namespace fs = std::filesystem;
using namespace splatsim;

namespace {

constexpr double kC1 = 0.4886025119029199;

// One Gaussian: mean (m), sigmas (m), identity rotation, opacity o, colour rgb (degree 0).
void add_gaussian(GaussianCloud& c, const Vec3d& mean, const Vec3d& sigma, double o, const Vec3d& rgb) {
  const std::size_t g = c.count;
  c.resize(g + 1);
  for (int a = 0; a < 3; ++a) {
    c.xyz[3 * g + a] = static_cast<float>(mean[a]);
    c.scale[3 * g + a] = static_cast<float>(std::log(sigma[a]));
    c.f_dc[3 * g + a] = static_cast<float>((rgb[a] - 0.5) / kShC0);
    c.normal[3 * g + a] = 0;
  }
  c.rot[4 * g] = 1;
  c.rot[4 * g + 1] = c.rot[4 * g + 2] = c.rot[4 * g + 3] = 0;
  c.opacity[g] = static_cast<float>(std::log(o / (1 - o)));
}

// Camera at the origin looking along +z with image x = world x, image y = world y.
CameraSpec axis_camera(int w, int h, double fov) {
  CameraSpec s;
  s.position = {0, 0, 0};
  s.look_at = {0, 0, 1};
  s.up = {0, -1, 0};
  s.fov_deg = fov;
  s.width = w;
  s.height = h;
  s.has_position = true;
  return s;
}

RenderedImage render_one(const GaussianCloud& c, const CameraSpec& s) {
  SplatRasterizer r;
  r.upload({&c});
  return r.render(make_pinhole(s));
}

float at(const RenderedImage& im, int x, int y, int ch) { return im.rgb[(static_cast<std::size_t>(y) * im.width + x) * 3 + ch]; }

// sigma of exp(-(p - centre)^2 / (2 sigma^2)) fitted to samples (p, value) with value above 5 %
// of the peak: least squares of ln(value) against (p - centre)^2.
double fit_sigma(const std::vector<double>& p, const std::vector<double>& v, double centre, double peak) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!(v[i] > 0.05 * peak)) continue;
    const double x = (p[i] - centre) * (p[i] - centre), y = std::log(v[i]);
    sx += x; sy += y; sxx += x * x; sxy += x * y; ++n;
  }
  EXPECT_GE(n, 5);
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);  // = -1 / (2 sigma^2)
  return std::sqrt(-1.0 / (2.0 * slope));
}

void expect_analytic_gaussian(const Vec3d& mean, const Vec3d& sigma) {
  const CameraSpec cam = axis_camera(255, 191, 40);
  const render::PinholeCamera pc = make_pinhole(cam);
  GaussianCloud c;
  const double o = 0.6, red = 0.8;
  add_gaussian(c, mean, sigma, o, {red, 0.5, 0.5});
  const RenderedImage im = render_one(c, cam);
  const double fx = pc.fx, fy = pc.fy, z = mean[2];
  const double u = fx * mean[0] / z + pc.cx, v = fy * mean[1] / z + pc.cy;
  // Sigma' = J Sigma J^T + 0.3 I with J = [[fx/z, 0, -fx x/z^2], [0, fy/z, -fy y/z^2]] (W = I).
  const double su = std::sqrt(sigma[0] * sigma[0] * fx * fx / (z * z) +
                              sigma[2] * sigma[2] * fx * fx * mean[0] * mean[0] / (z * z * z * z) + 0.3);
  const double sv = std::sqrt(sigma[1] * sigma[1] * fy * fy / (z * z) +
                              sigma[2] * sigma[2] * fy * fy * mean[1] * mean[1] / (z * z * z * z) + 0.3);
  ASSERT_EQ(mean[1], 0.0);  // the row through the centre is then a 1D Gaussian in u
  const int row = static_cast<int>(v), col = static_cast<int>(u);
  ASSERT_NEAR(row + 0.5, v, 1e-4);
  std::vector<double> px, vx, py, vy;
  for (int x = 0; x < im.width; ++x) px.push_back(x + 0.5), vx.push_back(at(im, x, row, 0));
  const double peak_u = o * red * std::exp(-0.5 * std::pow(col + 0.5 - u, 2) / (su * su));
  EXPECT_NEAR(at(im, col, row, 0), peak_u, 0.01 * peak_u);
  // Along the column nearest the centre: a Gaussian in v scaled by the u offset.
  for (int y = 0; y < im.height; ++y) py.push_back(y + 0.5), vy.push_back(at(im, col, y, 0));
  const double fu = fit_sigma(px, vx, u, peak_u), fv = fit_sigma(py, vy, v, peak_u);
  EXPECT_NEAR(fu / su, 1.0, 0.01) << "fitted sigma_u " << fu << " px, analytic " << su;
  EXPECT_NEAR(fv / sv, 1.0, 0.01) << "fitted sigma_v " << fv << " px, analytic " << sv;
  // The green and blue channels are 0.5 o exp(...) by the same footprint.
  EXPECT_NEAR(at(im, col, row, 1), peak_u * 0.5 / red, 1e-3 * peak_u);
}

}  // namespace

TEST(Render, OneGaussianIsTheAnalytic2DGaussianOnAxis) {
  expect_analytic_gaussian({0, 0, 2}, {0.01, 0.02, 0.05});
}

TEST(Render, OneGaussianOffAxisIsStretchedByTheJacobian) {
  // x/z = 0.25: the z extent adds (fx x sigma_z / z^2)^2 to the u variance, 30 % of the total.
  expect_analytic_gaussian({0.5, 0, 2}, {0.01, 0.01, 0.03});
}

TEST(Render, TwoGaussiansCompositeFrontToBackAndSwapWithDepth) {
  const CameraSpec cam = axis_camera(63, 63, 30);
  const int cx = 31, cy = 31;  // the pixel whose centre is on the axis
  const double a1 = 0.5, a2 = 0.7;
  const Vec3d red{1, 0, 0}, green{0, 1, 0};
  for (int swap = 0; swap < 2; ++swap) {
    const double z_red = swap ? 3 : 2, z_green = swap ? 2 : 3;
    GaussianCloud c;
    add_gaussian(c, {0, 0, z_red}, {0.05 * z_red, 0.05 * z_red, 0.05}, a1, red);
    add_gaussian(c, {0, 0, z_green}, {0.05 * z_green, 0.05 * z_green, 0.05}, a2, green);
    const RenderedImage im = render_one(c, cam);
    // Front one first: C = a_f c_f + (1 - a_f) a_b c_b.
    const double r = swap ? (1 - a2) * a1 : a1;
    const double g = swap ? a2 : (1 - a1) * a2;
    EXPECT_NEAR(at(im, cx, cy, 0), r, 1e-5) << "swap " << swap;
    EXPECT_NEAR(at(im, cx, cy, 1), g, 1e-5) << "swap " << swap;
    EXPECT_NEAR(at(im, cx, cy, 2), 0.0, 1e-6);
    EXPECT_NEAR(im.transmittance[cy * im.width + cx], (1 - a1) * (1 - a2), 1e-6);
  }
}

TEST(Render, ShDegreeOneColourFollowsTheViewDirection) {
  GaussianCloud c;
  c.sh_degree = 1;
  add_gaussian(c, {0.1, -0.2, 0.3}, {0.02, 0.02, 0.02}, 0.8, {0.5, 0.5, 0.5});
  // Per channel (k1, k2, k3) of the degree-1 band; f_rest is channel-major, 3 per channel.
  const double k[3][3] = {{0.3, -0.2, 0.1}, {-0.1, 0.25, 0.2}, {0.05, 0.1, -0.3}};
  for (int ch = 0; ch < 3; ++ch)
    for (int j = 0; j < 3; ++j) c.f_rest[ch * 3 + j] = static_cast<float>(k[ch][j]);
  const Vec3d eyes[3] = {{1.1, -0.2, 0.3}, {0.1, 0.8, 0.5}, {-0.4, -0.6, 1.2}};
  double first[3] = {0, 0, 0}, change = 0;
  for (int e = 0; e < 3; ++e) {
    CameraSpec cam;
    cam.position = eyes[e];
    cam.look_at = {0.1, -0.2, 0.3};
    cam.up = e == 2 ? Vec3d{1, 0, 0} : Vec3d{0, 0, 1};
    cam.width = 31;
    cam.height = 31;
    cam.fov_deg = 20;
    cam.has_position = true;
    const RenderedImage im = render_one(c, cam);
    Vec3d d{0.1 - eyes[e][0], -0.2 - eyes[e][1], 0.3 - eyes[e][2]};
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (double& x : d) x /= n;
    for (int ch = 0; ch < 3; ++ch) {
      const double colour = 0.5 - kC1 * d[1] * k[ch][0] + kC1 * d[2] * k[ch][1] - kC1 * d[0] * k[ch][2];
      EXPECT_NEAR(at(im, 15, 15, ch), 0.8 * std::max(colour, 0.0), 2e-6) << "eye " << e << " channel " << ch;
      if (e == 0) first[ch] = at(im, 15, 15, ch);
      else change = std::max(change, std::fabs(at(im, 15, 15, ch) - first[ch]));
    }
  }
  EXPECT_GT(change, 0.05);  // the view direction matters by far more than the tolerance
}

namespace {
const std::string kDonut = std::string(SPLATSIM_SHARED_DIR) + "/data/gs/gshairlod_donut_fused.ply";
}

TEST(Render, DonutCoversItsFrameWithItsMeanColour) {
  const GaussianCloud donut = read_gaussian_ply(kDonut);
  CameraSpec base;
  base.width = 640;
  base.height = 360;
  const CameraSpec cam = frame_on_bounds(base, {&donut});
  const RenderedImage im = render_one(donut, cam);
  std::size_t covered = 0;
  double mean[3] = {0, 0, 0}, ref[3] = {0, 0, 0};
  for (std::size_t p = 0; p < im.transmittance.size(); ++p) {
    if (im.transmittance[p] > 0.5) continue;
    ++covered;
    for (int ch = 0; ch < 3; ++ch) mean[ch] += im.rgb[3 * p + ch] / (1.0 - im.transmittance[p]);
  }
  for (std::size_t g = 0; g < donut.count; ++g)
    for (int ch = 0; ch < 3; ++ch) ref[ch] += std::max(0.0, 0.5 + kShC0 * donut.f_dc[3 * g + ch]);
  const double fraction = static_cast<double>(covered) / im.transmittance.size();
  std::printf("donut: %.4f of the pixels covered; mean colour %.4f %.4f %.4f, mean f_dc colour %.4f %.4f %.4f\n", fraction,
              mean[0] / covered, mean[1] / covered, mean[2] / covered, ref[0] / donut.count, ref[1] / donut.count,
              ref[2] / donut.count);
  // Framed automatically at 640x360 the donut covers 13.1 % of the pixels (opacity > 0.5). Its
  // mean colour there is (0.696, 0.576, 0.701) against the plain mean f_dc colour of all its
  // Gaussians (0.582, 0.496, 0.624): this view sees mostly the pink icing and none of the
  // underside, so the two differ by up to 0.114; a lost 0.5 offset or C0 factor moves them far more.
  EXPECT_NEAR(fraction, 0.131, 0.01);
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(mean[ch] / covered, ref[ch] / donut.count, 0.13) << "channel " << ch;
}

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
int run(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
}  // namespace

TEST(Render, CliWritesBitIdenticalFramesAndRejectsABadCamera) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_render_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "ply");
  fs::copy_file(kDonut, dir / "ply" / "frame_00000.ply");
  const std::string exe = std::string("OMP_NUM_THREADS=2 ") + SPLATSIM_EXE + " render " + dir.string();
  ASSERT_EQ(run(exe + " --size 320x240 --quiet > /dev/null"), 0);
  const fs::path png = dir / "preview" / "frame_00000.png";
  ASSERT_TRUE(fs::exists(png));
  const std::string first = slurp(png);
  EXPECT_GT(first.size(), 1000u);
  if (run("command -v ffmpeg > /dev/null 2>&1") == 0) EXPECT_TRUE(fs::exists(dir / "preview" / "preview.mp4"));
  ASSERT_EQ(run(exe + " --size 320x240 --no-video --quiet > /dev/null"), 0);
  EXPECT_TRUE(slurp(png) == first) << "second render differs";
  // Unique sort keys: the image does not depend on the thread count either.
  ASSERT_EQ(run("OMP_NUM_THREADS=1 " + std::string(SPLATSIM_EXE) + " render " + dir.string() +
                " --size 320x240 --no-video --quiet > /dev/null"),
            0);
  EXPECT_TRUE(slurp(png) == first) << "1-thread render differs from the 2-thread one";
  EXPECT_EQ(run(exe + " --camera 1,2,3 --quiet > /dev/null 2>&1"), 2);
  EXPECT_EQ(run(exe + " --camera 0,0,0,0,0,0 --quiet > /dev/null 2>&1"), 2);
  EXPECT_EQ(run(std::string(SPLATSIM_EXE) + " render " + (dir / "nothing").string() + " > /dev/null 2>&1"), 2);
  fs::remove_all(dir);
}

TEST(Render, CameraTableParsesAndRejectsBadValues) {
  if (!KeyRegistry::builtin().object("mpm")) GTEST_SKIP() << "the scenes below have an MPM object; this build has no MPM";
  const std::string sphere =
      "[[object]]\nname = \"a\"\nshape = \"sphere\"\ncenter = [0.5, 0.5, 0.5]\nradius = 0.1\n[object.material]\nmodel = \"fixed_corotated\"\n"
      "density = 1000\nyoungs_modulus = 1e5\npoisson_ratio = 0.3\n";
  const Scene s = parse_scene("[camera]\nposition = [1, 2, 3]\nlook_at = [0, 0, 0.5]\nfov_deg = 35\nwidth = 640\nheight = 480\n" + sphere,
                              "cam.toml");
  const CameraSpec c = camera_spec(s);
  EXPECT_TRUE(c.has_position);
  EXPECT_EQ(c.position[1], 2.0);
  EXPECT_EQ(c.look_at[2], 0.5);
  EXPECT_EQ(c.fov_deg, 35.0);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_FALSE(camera_spec(parse_scene(sphere, "nocam.toml")).has_position);
  for (const char* bad : {"[camera]\nfov_deg = 180\n", "[camera]\nwidth = 8\n", "[camera]\nposition = [1, 2, 3]\n",
                          "[camera]\nposition = [0, 0, 1]\nlook_at = [0, 0, 0]\n", "[camera]\nzoom = 2\n"}) {
    try {
      parse_scene(bad + sphere, "bad.toml");
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find("camera."), std::string::npos) << e.what();
    }
  }
}

TEST(Render, OrbitViewsTurnAboutUpAtTheSameDistanceAndHeight) {
  CameraSpec start;
  start.position = {1.0, -1.5, 0.8};
  start.look_at = {0.1, 0.2, 0.3};
  start.up = {0, 0, 2};  // any length
  start.has_position = true;
  const double dx = 0.9, dy = -1.7;  // horizontal offset of the start
  for (int k = 0; k <= 8; ++k) {
    const CameraSpec v = orbit_view(start, k, 8);
    const double ex = v.position[0] - 0.1, ey = v.position[1] - 0.2;
    EXPECT_NEAR(v.position[2], 0.8, 1e-12) << k;                                // height kept
    EXPECT_NEAR(ex * ex + ey * ey, dx * dx + dy * dy, 1e-12) << k;              // distance kept
    const double a = 2 * M_PI * k / 8;                                           // counter-clockwise about +z
    EXPECT_NEAR(ex, dx * std::cos(a) - dy * std::sin(a), 1e-12) << k;
    EXPECT_NEAR(ey, dx * std::sin(a) + dy * std::cos(a), 1e-12) << k;
    EXPECT_EQ(v.look_at[0], start.look_at[0]);
  }
}

TEST(Render, CliRendersOneSplatFileAndItsOrbit) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_orbit_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(kDonut, dir / "donut.ply");
  const std::string exe = std::string("OMP_NUM_THREADS=2 ") + SPLATSIM_EXE + " render " + (dir / "donut.ply").string() +
                          " --size 160x120 --no-video --quiet";
  ASSERT_EQ(run(exe + " > /dev/null"), 0);
  const std::string still = slurp(dir / "donut_preview" / "frame_00000.png");
  ASSERT_GT(still.size(), 500u);
  ASSERT_EQ(run(exe + " --orbit 4 --out " + (dir / "orbit").string() + " > /dev/null"), 0);
  std::vector<std::string> views;
  for (int k = 0; k < 4; ++k) views.push_back(slurp(dir / "orbit" / ("frame_0000" + std::to_string(k) + ".png")));
  EXPECT_FALSE(fs::exists(dir / "orbit" / "frame_00004.png"));
  EXPECT_TRUE(views[0] == still) << "the orbit's first view is not the still render";
  for (int k = 1; k < 4; ++k) EXPECT_FALSE(views[k] == views[0]) << "view " << k << " looks like view 0";
  EXPECT_EQ(run(exe + " --orbit -3 > /dev/null 2>&1"), 2);
  fs::remove_all(dir);
}
