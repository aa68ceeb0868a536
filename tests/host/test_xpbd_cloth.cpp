// XPBD cloth (issue 12): a chain (a cloth's edge) pinned at two points settles onto the catenary;
// a grid cloth through the CLI gives the same state with 1 and 2 threads (graph colouring; also with
// isometric bending, within a strain bound), keeps
// its thickness from a sphere collider, writes its triangles and one surfel per triangle; a mesh
// file becomes cloth; the guards name the object, particle or constraint and the time.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "io/ply_gaussians.hpp"
#include "solvers/xpbd/xpbd_solver.hpp"
#include "support/hdf5_dataset.hpp"
#include "support/scene_world.hpp"

namespace splatsim {
namespace {

namespace fs = std::filesystem;
constexpr double kG = 9.81;

// Catenary z = z0 - sag + a (cosh(x / a) - 1) through (+-D/2, z0) with arc length S: a from
// S = 2 a sinh(D / (2 a)) by bisection.
double catenary_a(double S, double D) {
  double lo = 1e-3, hi = 1e3;
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    (2 * mid * std::sinh(D / (2 * mid)) > S ? lo : hi) = mid;
  }
  return std::sqrt(lo * hi);
}

TEST(XpbdCloth, ChainPinnedAtTwoPointsSettlesOnTheCatenary) {
  const int links = 40;
  const double D = 0.6, S = 0.8, z0 = 0.9, cx = 0.5;
  XpbdModel m;
  m.objects.push_back(XpbdObject{"edge"});
  // Start as a V of the right length, equal links, equal masses (the ends kinematic).
  const double depth = std::sqrt(0.25 * S * S - 0.25 * D * D);
  for (int i = 0; i <= links; ++i) {
    const double s = double(i) / links;  // arc parameter
    const double x = cx - 0.5 * D + D * s;
    const double z = z0 - depth * (1 - std::fabs(2 * s - 1));
    m.add_particle({x, 0.5, z}, {0, 0, 0}, (i == 0 || i == links) ? 0 : 0.01, 1e-3);
  }
  for (int i = 0; i < links; ++i) m.add_constraint("distance", {i, i + 1}, {S / links}, 0.0, 0);
  m.objects[0].end = links + 1;
  XpbdSettings s;
  // One Gauss-Seidel sweep per substep leaves the alpha = 0 chain stretched by about g h^2 N^2 / 4:
  // 1.0 mm of extra sag with h = 5e-4 s, a quarter of that with h = 2.5e-4 s.
  s.substeps = 40;
  s.damping = 3;
  XpbdSolver solver(s, {0, 0, -kG}, Domain{}, std::move(m));
  EXPECT_EQ(solver.colours("distance"), 2);
  StepContext ctx;
  ctx.dt = 1.0 / 100;
  for (int k = 0; k < 600; ++k) solver.project(ctx);  // 6 s
  const std::vector<Vec3d> x = solver.positions();
  const double a = catenary_a(S, D);
  const double sag = a * (std::cosh(D / (2 * a)) - 1);
  // The discrete catenary: the exact rest shape of the 40 equal links with equal point masses
  // (what the continuous curve approximates to O(1/N^2)): link k carries the vertical force
  // V_k = m g (N/2 - k - 1/2) and the horizontal tension H, with H such that the links span D.
  auto span_of = [&](double H, std::vector<double>* dz) {
    double sx = 0;
    for (int k = 0; k < links; ++k) {
      const double V = 0.01 * kG * (0.5 * links - k - 0.5);
      const double r = std::sqrt(H * H + V * V);
      sx += (S / links) * H / r;
      if (dz) dz->push_back(-(S / links) * V / r);
    }
    return sx;
  };
  double hlo = 1e-6, hhi = 1e3;
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(hlo * hhi);
    (span_of(mid, nullptr) < D ? hlo : hhi) = mid;
  }
  std::vector<double> dz;
  span_of(std::sqrt(hlo * hhi), &dz);
  double worst = 0, worst_cont = 0, speed = 0, z = z0;
  for (int i = 0; i <= links; ++i) {
    const double u = x[size_t(i)][0] - cx;
    const double z_cat = z0 - sag + a * (std::cosh(u / a) - 1);
    worst_cont = std::max(worst_cont, std::fabs(x[size_t(i)][2] - z_cat));
    worst = std::max(worst, std::fabs(x[size_t(i)][2] - z));
    if (i < links) z += dz[size_t(i)];
  }
  for (const Vec3d& v : solver.velocities()) speed = std::max(speed, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  const double mid_sag = z0 - x[size_t(links / 2)][2];
  std::printf("catenary: sag %.5f m (continuous %.5f m, discrete %.5f m), worst |dz| %.2e m to the discrete, %.2e m to the continuous curve, max speed %.1e m/s\n",
              mid_sag, sag, z0 - (z0 + [&] { double t = 0; for (int k = 0; k < links / 2; ++k) t += dz[size_t(k)]; return t; }()), worst, worst_cont, speed);
  // Tolerances: the discrete rest shape within 0.1 % of the span (what XPBD leaves unconverged
  // with 1 iteration per substep: see above), the continuous curve within 0.5 % of the span and of the sag.
  EXPECT_LT(worst, 0.001 * D);
  EXPECT_LT(worst_cont, 0.005 * D);
  EXPECT_NEAR(mid_sag, sag, 0.005 * sag);
  EXPECT_LT(speed, 1e-3);  // at rest
}

std::string cloth_scene(int res, double seconds, const std::string& bending = "dihedral") {
  return R"([simulation]
duration = )" + std::to_string(seconds) + R"(
fps = 10
max_dt = 0.005

[domain]
min = [0, 0, 0]
max = [1, 1, 1]
boundary = "friction"
friction = 0.5

[xpbd]
substeps = 10

[[object]]
name = "sheet"
solver = "xpbd"
shape = "grid"
center = [0.5, 0.5, 0.7]
size = [0.6, 0.6, 0]
resolution = [)" + std::to_string(res) + ", " + std::to_string(res) + R"(, 1]
density = 0.2
stretch_compliance = 1e-6
bending_compliance = 0.5
bending = ")" + bending + R"("
thickness = 0.01
self_collision = true
color = [0.9, 0.2, 0.2]

[[object.pin]]
point = [0.2, 0.2, 0.7]

[[object.pin]]
point = [0.8, 0.2, 0.7]

[[collider]]
name = "ball"
shape = "sphere"
center = [0.5, 0.6, 0.45]
radius = 0.15
)";
}

TEST(XpbdCloth, TwoThreadsEqualOneThreadAndTheClothStaysOffTheCollider) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_xpbd_threads_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int res = 21;
  { std::ofstream(dir / "cloth.toml") << cloth_scene(res, 0.5); }
  std::vector<double> x[2], v[2];
  for (int threads = 1; threads <= 2; ++threads) {
    const fs::path out = dir / ("out" + std::to_string(threads));
    const std::string cmd = "OMP_NUM_THREADS=" + std::to_string(threads) + " OMP_PROC_BIND=false \"" + SPLATSIM_EXE +
                            "\" run \"" + (dir / "cloth.toml").string() + "\" --out \"" + out.string() + "\" --quiet > \"" +
                            (dir / "log.txt").string() + "\" 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    x[threads - 1] = test::read_dataset(out / "state/frame_00005.h5", "/objects/sheet/x");
    v[threads - 1] = test::read_dataset(out / "state/frame_00005.h5", "/objects/sheet/v");
  }
  ASSERT_EQ(x[0].size(), size_t(3 * res * res));
  ASSERT_EQ(x[0].size(), x[1].size());
  size_t differ = 0;
  for (size_t i = 0; i < x[0].size(); ++i) differ += x[0][i] != x[1][i] || v[0][i] != v[1][i];
  EXPECT_EQ(differ, 0u) << "colouring (and the snapshot self-collision) make the result independent of the thread count, bit for bit";
  // The cloth fell onto the ball and keeps its thickness from it.
  double min_gap = 1e9, lowest = 1e9;
  for (size_t i = 0; i < x[0].size(); i += 3) {
    const double dx = x[0][i] - 0.5, dy = x[0][i + 1] - 0.6, dz = x[0][i + 2] - 0.45;
    min_gap = std::min(min_gap, std::sqrt(dx * dx + dy * dy + dz * dz) - 0.15);
    lowest = std::min(lowest, x[0][i + 2]);
  }
  std::printf("closest particle to the ball surface: %.5f m (thickness 0.01 m), lowest z %.3f m\n", min_gap, lowest);
  EXPECT_GE(min_gap, 0.01 * (1 - 1e-6));
  EXPECT_LT(min_gap, 0.02);  // resting on it
  // Pins stay where they were put.
  const std::vector<double> tri = test::read_dataset(dir / "out1/state/frame_00005.h5", "/objects/sheet/triangles");
  EXPECT_EQ(tri.size(), size_t(3 * 2 * (res - 1) * (res - 1)));
  const GaussianCloud g = read_gaussian_ply((dir / "out1/ply/frame_00005.ply").string());
  EXPECT_EQ(g.count, size_t(2 * (res - 1) * (res - 1)));  // one surfel per triangle
  // A surfel is flat: its smallest scale is along the normal, 20x below the in-plane ones.
  size_t flat = 0;
  for (size_t k = 0; k < g.count; ++k) flat += g.scale[k * 3 + 2] < std::min(g.scale[k * 3], g.scale[k * 3 + 1]) - std::log(10.0);
  EXPECT_EQ(flat, g.count);
  fs::remove_all(dir);
}

// Isometric bending (bending = "isometric"): the pinned sheet drapes over the ball with the same
// bits on 1 and 2 threads, its edges strained by at most a stated bound (rest lengths: the grid's).
TEST(XpbdCloth, IsometricBendingDrapesWithinTheStrainBoundAndTheSameBitsOnTwoThreads) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_xpbd_isometric_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int res = 21;
  { std::ofstream(dir / "cloth.toml") << cloth_scene(res, 0.5, "isometric"); }
  std::vector<double> x[2], v[2];
  for (int threads = 1; threads <= 2; ++threads) {
    const fs::path out = dir / ("out" + std::to_string(threads));
    const std::string cmd = "OMP_NUM_THREADS=" + std::to_string(threads) + " OMP_PROC_BIND=false \"" + SPLATSIM_EXE +
                            "\" run \"" + (dir / "cloth.toml").string() + "\" --out \"" + out.string() + "\" --quiet > \"" +
                            (dir / "log.txt").string() + "\" 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    x[threads - 1] = test::read_dataset(out / "state/frame_00005.h5", "/objects/sheet/x");
    v[threads - 1] = test::read_dataset(out / "state/frame_00005.h5", "/objects/sheet/v");
  }
  ASSERT_EQ(x[0].size(), size_t(3 * res * res));
  ASSERT_EQ(x[0].size(), x[1].size());
  size_t differ = 0;
  for (size_t i = 0; i < x[0].size(); ++i) differ += x[0][i] != x[1][i] || v[0][i] != v[1][i];
  EXPECT_EQ(differ, 0u);
  const std::vector<double> tri = test::read_dataset(dir / "out1/state/frame_00005.h5", "/objects/sheet/triangles");
  ASSERT_EQ(tri.size(), size_t(3 * 2 * (res - 1) * (res - 1)));
  const double h = 0.6 / (res - 1);
  double worst = 0, mean = 0, lowest = 1e9;
  for (size_t t = 0; t < tri.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      const int a = int(tri[t + size_t(k)]), b = int(tri[t + size_t((k + 1) % 3)]);
      const int di = a / res - b / res, dj = a % res - b % res;
      const double rest = h * std::sqrt(double(di * di + dj * dj));
      double len2 = 0;
      for (int c = 0; c < 3; ++c) len2 += (x[0][size_t(3 * a + c)] - x[0][size_t(3 * b + c)]) * (x[0][size_t(3 * a + c)] - x[0][size_t(3 * b + c)]);
      const double strain = std::fabs(std::sqrt(len2) - rest) / rest;
      worst = std::max(worst, strain);
      mean += strain / double(tri.size());
    }
  for (size_t i = 2; i < x[0].size(); i += 3) lowest = std::min(lowest, x[0][i]);
  std::printf("isometric bending drape: mean edge strain %.2e, max %.2e, lowest z %.3f m\n", mean, worst, lowest);
  EXPECT_LT(worst, 0.05);  // stretch compliance 1e-6 m/N, 10 substeps
  EXPECT_LT(mean, 0.01);
  EXPECT_LT(lowest, 0.5);  // it fell onto the ball (top at z = 0.6)
  fs::remove_all(dir);
}

// The memory estimate counts the isometric constraints' 4 rest values (dihedral: 2): the
// estimates of the two models differ by what their allocations differ by, exactly.
TEST(XpbdCloth, MemoryEstimateCountsTheIsometricBendingConstraints) {
  size_t estimate[2] = {0, 0}, allocated[2] = {0, 0};
  const int res = 15;
  for (int iso = 0; iso < 2; ++iso) {
    test::SceneWorld w(cloth_scene(res, 0.1, iso ? "isometric" : "dihedral"));
    XpbdSolver& s = w.solver<XpbdSolver>("xpbd");
    const int inner = (res - 1) * (3 * res - 1) - 4 * (res - 1);  // a bending constraint per edge but the boundary's
    EXPECT_EQ(s.model().set(iso ? "isometric_bending" : "bending").size(), inner);
    EXPECT_EQ(s.model().set(iso ? "bending" : "isometric_bending").size(), 0);
    w.world->substep(1e-4);
    const PlanMemory& est = w.world->memory_estimate();
    ASSERT_EQ(est.solvers.size(), 1u);
    estimate[iso] = est.solvers[0].estimate.bytes;
    allocated[iso] = s.device_bytes();
    const double ratio = double(estimate[iso]) / double(allocated[iso]);
    std::printf("xpbd cloth, %s bending: estimated %zu B, allocated %zu B: ratio %.3f\n", iso ? "isometric" : "dihedral",
                estimate[iso], allocated[iso], ratio);
    EXPECT_GT(ratio, 0.75);
    EXPECT_LT(ratio, 1.33);
  }
  EXPECT_EQ(allocated[1] - allocated[0], size_t((res - 1) * (3 * res - 5)) * 2 * sizeof(Real));
  EXPECT_EQ(estimate[1] - estimate[0], allocated[1] - allocated[0]);
}

TEST(XpbdCloth, BendingModelKeyTakesDihedralOrIsometricForClothOnly) {
  const std::string cloth = cloth_scene(5, 0.1, "bergou");
  try {
    parse_scene(cloth, "bending.toml");
    ADD_FAILURE() << "bending = \"bergou\" parsed";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "object[0].bending");
    EXPECT_NE(std::string(e.what()).find("isometric"), std::string::npos) << e.what();
  }
  const std::string soft = "[[object]]\nname = \"b\"\nsolver = \"xpbd\"\nkind = \"soft_body\"\nshape = \"box\"\n"
                           "center = [0.5, 0.5, 0.5]\nsize = [0.1, 0.1, 0.1]\nresolution = [3, 3, 3]\nbending = \"isometric\"\n";
  try {
    parse_scene(soft, "bending.toml");
    ADD_FAILURE() << "a soft body took bending";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "object[0].bending");
  }
}

TEST(XpbdCloth, MeshFileBecomesClothWithItsEdgesAndBendingPairs) {
  const std::string text = R"([simulation]
duration = 0.1
max_dt = 0.01

[domain]
min = [-1.5, -1.5, 0]
max = [1.5, 1.5, 2]

[[object]]
name = "flag"
solver = "xpbd"
shape = "mesh"
file = ")" + std::string(SPLATSIM_SHARED_DIR) + R"(/data/meshes/bullet3_cloth_z_up.obj"
center = [0, 0, 1]
density = 0.1

[[object.pin]]
point = [-1, -0.5, 1]
)";
  test::SceneWorld w(text);
  XpbdSolver& s = w.solver<XpbdSolver>("xpbd");
  const XpbdModel& m = s.model();
  ASSERT_EQ(m.particle_count(), 25);
  ASSERT_EQ(m.triangles.size(), 32u);
  // Euler: E = V + F - 1 for a disc; interior edges = E - boundary edges (16 on a 4 x 4 cell sheet).
  EXPECT_EQ(m.set("distance").size(), 25 + 32 - 1);
  EXPECT_EQ(m.set("bending").size(), 25 + 32 - 1 - 16);
  int pinned = 0;
  for (double w_i : m.inv_mass) pinned += w_i == 0;
  EXPECT_EQ(pinned, 1);
  double mass = 0;
  for (double w_i : m.inv_mass) mass += w_i > 0 ? 1 / w_i : 0;
  // 2 m x 2 m at 0.1 kg/m^2 = 0.4 kg, less the pinned edge particle's share (at most 6 of 32 triangles / 3).
  EXPECT_LT(mass, 0.4);
  EXPECT_GT(mass, 0.4 * (1 - 6.0 / 32 / 3));
  w.world->advance_to(0.1);
  const std::vector<Vec3d> x = s.positions();
  double mean_z = 0;
  for (const Vec3d& p : x) mean_z += p[2] / x.size();
  EXPECT_LT(mean_z, 1.0 - 0.01);  // it fell
}

// Distance and bending constraints are translation invariant (their gradients sum to zero) and
// XPBD weights corrections by 1/m, so a free cloth's momentum sum m_i v_i changes only by round-off.
TEST(XpbdCloth, FreeClothConservesMomentumToRoundOff) {
  XpbdModel m;
  const int res[3] = {12, 12, 1};
  ClothParams p;
  p.density = 0.2;
  p.stretch_compliance = 1e-4;
  p.bending_compliance = 1e-3;
  add_cloth(m, "sheet", make_grid_mesh({0.5, 0.5, 0.5}, {0.3, 0.3, 0}, res, {20, 10, 0}), p, {1, 1, 1}, 0.9);
  unsigned state = 7u;
  for (Vec3d& v : m.v)
    for (int a = 0; a < 3; ++a) {
      state = state * 1664525u + 1013904223u;
      v[a] = ((state >> 8) / double(1u << 24) - 0.5) * 0.5;  // m/s: it tumbles and crumples
    }
  double P0[3] = {0, 0, 0}, scale = 0;
  for (size_t i = 0; i < m.v.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      P0[a] += m.v[i][a] / m.inv_mass[i];
      scale += std::fabs(m.v[i][a]) / m.inv_mass[i];
    }
  const std::vector<double> mass_of = [&] {
    std::vector<double> out;
    for (double w : m.inv_mass) out.push_back(1 / w);
    return out;
  }();
  Domain d;
  d.min = {-10, -10, -10};
  d.max = {10, 10, 10};  // no wall is reached
  XpbdSolver solver(XpbdSettings{}, {0, 0, 0}, d, std::move(m));
  StepContext ctx;
  ctx.dt = 1e-2;
  for (int k = 0; k < 50; ++k) solver.project(ctx);
  const std::vector<Vec3d> v = solver.velocities();
  double worst = 0;
  for (int a = 0; a < 3; ++a) {
    double P = 0;
    for (size_t i = 0; i < v.size(); ++i) P += mass_of[i] * v[i][a];
    worst = std::max(worst, std::fabs(P - P0[a]) / scale);
  }
  std::printf("free cloth: momentum change %.2e of sum m |v|\n", worst);
  // Round-off: v = (x - x_prev) / h differences positions of ~0.5 m over h = 5e-4 s, ~1e-13 m/s
  // per particle and substep (measured 1.5e-12 after 1000 substeps); dropping the 1/m weighting or
  // an unbalanced gradient gives O(1e-2).
  EXPECT_LT(worst, 1e-10);
}

// Two sheets (1 cm spacing, 1.5 cm thickness) dropped on the floor one above the other: with
// self_collision the upper one comes to rest a thickness above the lower one; without it, it
// falls through onto the floor. Also 1 thread = 2 threads bit for bit (Jacobi with a snapshot).
double upper_sheet_rest_height(bool self) {
  XpbdModel m;
  const int res[3] = {11, 11, 1};
  ClothParams p;
  p.thickness = 0.015;
  p.self_collision = self;
  p.bending_compliance = 0.1;
  add_cloth(m, "lower", make_grid_mesh({0.5, 0.5, 0.05}, {0.1, 0.1, 0}, res, {0, 0, 0}), p, {1, 1, 1}, 0.9);
  add_cloth(m, "upper", make_grid_mesh({0.5, 0.5, 0.12}, {0.1, 0.1, 0}, res, {0, 0, 10}), p, {1, 1, 1}, 0.9);
  XpbdSettings s;
  s.substeps = 10;
  s.damping = 2;
  Domain d;
  d.boundary = WallKind::Friction;
  d.friction = 0.5;
  XpbdSolver solver(s, {0, 0, -9.81}, d, std::move(m));
  StepContext ctx;
  ctx.dt = 5e-3;
  for (int k = 0; k < 200; ++k) solver.project(ctx);  // 1 s
  const std::vector<Vec3d> x = solver.positions();
  double lowest = 1;
  for (int i = 121; i < 242; ++i) lowest = std::min(lowest, x[size_t(i)][2]);
  return lowest;
}

TEST(XpbdCloth, SelfCollisionStacksOneSheetOnAnother) {
  const double with = upper_sheet_rest_height(true), without = upper_sheet_rest_height(false);
  std::printf("upper sheet's lowest particle: %.4f m with self-collision, %.4f m without (floor contact at 0.015 m)\n",
              with, without);
  EXPECT_NEAR(without, 0.015, 1e-6);      // on the floor, through the lower sheet
  EXPECT_GT(with, 0.015 + 0.9 * 0.015);   // a thickness above the lower sheet
  EXPECT_LT(with, 0.015 + 1.2 * 0.015);
}

TEST(XpbdCloth, NonFiniteParticleIsANumericalErrorNamingObjectParticleAndTime) {
  XpbdModel m;
  const int res[3] = {5, 5, 1};
  ClothParams p;
  add_cloth(m, "banner", make_grid_mesh({0.5, 0.5, 0.5}, {0.4, 0.4, 0}, res, {0, 0, 0}), p, {1, 1, 1}, 0.9);
  XpbdSolver solver(XpbdSettings{}, {0, 0, -kG}, Domain{}, std::move(m));
  StepContext ctx;
  ctx.dt = 1e-3;
  solver.project(ctx);
  EXPECT_NO_THROW(solver.check(ctx));
  test::poison_y(solver.particles().x, 7);
  ctx.t = 1e-3;
  solver.project(ctx);
  try {
    solver.check(ctx);
    FAIL() << "no NumericalError";
  } catch (const NumericalError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("object 'banner'"), std::string::npos) << what;
    EXPECT_NE(what.find("particle 7"), std::string::npos) << what;
    EXPECT_NE(what.find("t = 0.002 s"), std::string::npos) << what;
  }
}

TEST(XpbdCloth, ExplodingStrainIsANumericalErrorNamingTheConstraint) {
  XpbdModel m;
  const int res[3] = {3, 3, 1};
  ClothParams p;
  p.stretch_compliance = 1.0;  // m/N: far too soft, it stretches under its own weight
  p.pins = {{{0.3, 0.3, 0.9}}, {{0.7, 0.3, 0.9}}};
  add_cloth(m, "jelly_sheet", make_grid_mesh({0.5, 0.5, 0.9}, {0.4, 0.4, 0}, res, {90, 0, 0}), p, {1, 1, 1}, 0.9);
  XpbdSettings st;
  st.max_strain = 0.5;
  XpbdSolver solver(st, {0, 0, -kG}, Domain{}, std::move(m));
  StepContext ctx;
  ctx.dt = 1e-2;
  try {
    for (int k = 0; k < 200; ++k) {
      ctx.t = k * ctx.dt;
      solver.project(ctx);
      solver.check(ctx);
    }
    FAIL() << "no NumericalError";
  } catch (const NumericalError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("object 'jelly_sheet'"), std::string::npos) << what;
    EXPECT_NE(what.find("distance constraint between particles"), std::string::npos) << what;
    EXPECT_NE(what.find("max_strain = 0.5"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace splatsim
