// XPBD soft bodies on tetrahedra (issue 12): a lattice cube of Kuhn tets; an incompressible
// (hydrostatic alpha = 0) Neo-Hookean cube dropped on the ground keeps its volume within 1 %; the
// stable Neo-Hookean rows (Macklin & Mueller 2021), solved together, hold the rest state without
// gravity; Neo-Hookean and tet volume gradients match finite differences; the tet volume
// constraint restores a squashed tet; the scene path builds the surface.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "assets/mesh.hpp"
#include "solvers/xpbd/xpbd_solver.hpp"
#include "support/scene_world.hpp"

namespace splatsim {
namespace {

double total_volume(const XpbdModel& m, const std::vector<Vec3d>& x) {
  double v = 0;
  for (const auto& t : m.tets) {
    Vec3<double> p[4], g[4];
    for (int k = 0; k < 4; ++k) p[k] = vec3(x[size_t(t[size_t(k)])][0], x[size_t(t[size_t(k)])][1], x[size_t(t[size_t(k)])][2]);
    const double zero = 0;
    v += xpbd::TetVolume::evaluate<double>(p, &zero, g);
  }
  return v;
}

TEST(XpbdSoftBody, LatticeCubeHasSixTetsPerCellAndItsSurface) {
  XpbdModel m;
  const int res[3] = {5, 5, 5};
  add_soft_body(m, "cube", {0.5, 0.5, 0.5}, {0.2, 0.2, 0.2}, res, SoftBodyParams{}, {1, 1, 1}, 0.9);
  EXPECT_EQ(m.particle_count(), 125);
  EXPECT_EQ(m.tets.size(), 6u * 64u);
  EXPECT_EQ(m.triangles.size(), 6u * 16u * 2u);  // 6 faces of 4 x 4 cells, 2 triangles each
  EXPECT_NEAR(total_volume(m, m.x), 0.008, 1e-15);
  double mass = 0;
  for (double w : m.inv_mass) mass += 1 / w;
  EXPECT_NEAR(mass, 1000 * 0.008, 1e-12);
  // Every surface triangle faces outward: its normal points away from the cube's centre.
  int outward = 0;
  for (const auto& t : m.triangles) {
    const Vec3d a = m.x[size_t(t[0])], b = m.x[size_t(t[1])], c = m.x[size_t(t[2])];
    const Vec3<double> n = cross(vec3(b[0] - a[0], b[1] - a[1], b[2] - a[2]), vec3(c[0] - a[0], c[1] - a[1], c[2] - a[2]));
    outward += dot(n, vec3((a[0] + b[0] + c[0]) / 3 - 0.5, (a[1] + b[1] + c[1]) / 3 - 0.5, (a[2] + b[2] + c[2]) / 3 - 0.5)) > 0;
  }
  EXPECT_EQ(outward, int(m.triangles.size()));
}

TEST(XpbdSoftBody, NeoHookeanAndTetVolumeGradientsMatchFiniteDifferences) {
  const double prm[10] = {1.3, 0.2, -0.1, 0.05, 0.9, 0.3, -0.2, 0.1, 1.1, 1.25};  // Dm^-1 and gamma
  const double v0 = 0.1;
  Vec3<double> p[4] = {vec3(0.1, 0.0, 0.05), vec3(1.0, 0.1, 0.0), vec3(0.2, 1.1, -0.1), vec3(0.0, 0.3, 0.9)};
  Vec3<double> g[2][4], gv[4], scratch[2][4], sv[4];
  double value[2];
  xpbd::NeoHookean::evaluate_rows<double>(p, prm, value, g);
  xpbd::TetVolume::evaluate<double>(p, &v0, gv);
  const double eps = 1e-6;
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a) {
      Vec3<double> q[4] = {p[0], p[1], p[2], p[3]};
      double up[2], dn[2];
      q[k][a] += eps;
      xpbd::NeoHookean::evaluate_rows<double>(q, prm, up, scratch);
      const double vu = xpbd::TetVolume::evaluate<double>(q, &v0, sv);
      q[k][a] -= 2 * eps;
      xpbd::NeoHookean::evaluate_rows<double>(q, prm, dn, scratch);
      const double vd = xpbd::TetVolume::evaluate<double>(q, &v0, sv);
      for (int r = 0; r < 2; ++r) EXPECT_NEAR(g[r][k][a], (up[r] - dn[r]) / (2 * eps), 1e-7) << "row " << r << " particle " << k << " axis " << a;
      EXPECT_NEAR(gv[k][a], (vu - vd) / (2 * eps), 1e-8) << "volume, particle " << k << " axis " << a;
    }
}

TEST(XpbdSoftBody, TetVolumeConstraintRestoresASquashedTet) {
  XpbdModel m;
  m.objects.push_back(XpbdObject{"tet"});
  m.add_particle({0, 0, 0}, {0, 0, 0}, 1, 1e-3);
  m.add_particle({1, 0, 0}, {0, 0, 0}, 1, 1e-3);
  m.add_particle({0, 1, 0}, {0, 0, 0}, 1, 1e-3);
  m.add_particle({0, 0, 0.5}, {0, 0, 0}, 1, 1e-3);  // squashed: V = 1/12, rest 1/6
  m.objects[0].end = 4;
  m.add_constraint("tet_volume", {0, 1, 2, 3}, {1.0 / 6}, 0.0, 0);
  XpbdSettings s;
  s.substeps = 1;
  s.iterations = 20;
  Domain d;
  d.min = {-5, -5, -5};
  d.max = {5, 5, 5};
  XpbdSolver solver(s, {0, 0, 0}, d, XpbdModel(m));
  StepContext ctx;
  ctx.dt = 1e-2;
  solver.project(ctx);
  const std::vector<Vec3d> x = solver.positions();
  Vec3<double> p[4], g[4];
  for (int k = 0; k < 4; ++k) p[k] = vec3(x[size_t(k)][0], x[size_t(k)][1], x[size_t(k)][2]);
  const double zero = 0;
  EXPECT_NEAR(xpbd::TetVolume::evaluate<double>(p, &zero, g), 1.0 / 6, 1e-10);
  // Equal masses, gradients summing to zero: the centre of mass stays where it was.
  double c[3] = {0, 0, 0};
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a) c[a] += (x[size_t(k)][a] - m.x[size_t(k)][a]) / 4;
  for (double v : c) EXPECT_NEAR(v, 0, 1e-15);
}

TEST(XpbdSoftBody, StableNeoHookeanRestStateStaysAtRest) {
  XpbdModel m;
  const int res[3] = {4, 4, 4};
  SoftBodyParams p;
  p.youngs_modulus = 1e5;
  p.poisson_ratio = 0.3;
  add_soft_body(m, "cube", {0.5, 0.5, 0.5}, {0.2, 0.2, 0.2}, res, p, {1, 1, 1}, 0.9);
  const std::vector<Vec3d> x0 = m.x;
  XpbdSettings s;
  s.substeps = 10;
  XpbdSolver solver(s, {0, 0, 0}, Domain{}, std::move(m));
  StepContext ctx;
  ctx.dt = 1e-2;
  for (int k = 0; k < 50; ++k) solver.project(ctx);
  const std::vector<Vec3d> x = solver.positions();
  double moved = 0;
  for (size_t i = 0; i < x.size(); ++i)
    for (int a = 0; a < 3; ++a) moved = std::max(moved, std::fabs(x[i][a] - x0[i][a]));
  EXPECT_LT(moved, 1e-12);  // gamma = 1 + mu / lambda makes F = I the equilibrium of both constraints
}

TEST(XpbdSoftBody, IncompressibleCubeOnTheGroundKeepsItsVolumeWithinOnePercent) {
  XpbdModel m;
  const int res[3] = {5, 5, 5};
  SoftBodyParams p;
  p.youngs_modulus = 2e4;  // soft: it squashes visibly on impact
  p.poisson_ratio = 0.5;   // hydrostatic rows with alpha = 0: det F = 1 per tet
  p.thickness = 0.002;
  p.velocity = {0, 0, -2};
  add_soft_body(m, "jelly", {0.5, 0.5, 0.2}, {0.2, 0.2, 0.2}, res, p, {1, 1, 1}, 0.9);
  EXPECT_EQ(m.set("neo_hookean").size(), 384);
  const double v0 = total_volume(m, m.x);
  XpbdSettings s;
  s.substeps = 20;  // 10 gives a worst volume error of 6.6e-3, 20 of 1.4e-3
  s.damping = 5;  // 1/s: the jelly's wobble dies out within the run
  Domain d;
  d.boundary = WallKind::Friction;
  d.friction = 0.5;
  XpbdSolver solver(s, {0, 0, -9.81}, d, XpbdModel(m));
  StepContext ctx;
  ctx.dt = 1.0 / 200;
  double worst = 0, lowest = 1, squash = 1;
  for (int k = 0; k < 300; ++k) {  // 1.5 s: falls 0.1 m at 2 m/s, hits, squashes, settles
    solver.project(ctx);
    const std::vector<Vec3d> x = solver.positions();
    worst = std::max(worst, std::fabs(total_volume(m, x) - v0) / v0);
    double lo = 1, hi = 0;
    for (const Vec3d& q : x) lo = std::min(lo, q[2]), hi = std::max(hi, q[2]);
    lowest = std::min(lowest, lo);
    squash = std::min(squash, (hi - lo) / 0.2);
  }
  std::printf("incompressible cube: worst volume error %.2e, lowest z %.4f m, most squashed height %.3f of 0.2 m\n", worst,
              lowest, squash);
  EXPECT_LT(worst, 0.01);
  EXPECT_GE(lowest, 0.002 * (1 - 1e-9));  // kept its thickness from the floor
  EXPECT_LT(squash, 0.97);                // it did deform on impact
  const std::vector<Vec3d> v = solver.velocities();
  double speed = 0;
  for (const Vec3d& q : v) speed = std::max(speed, std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]));
  std::printf("largest speed at the end %.3e m/s\n", speed);
  EXPECT_LT(speed, 0.05);  // at rest on the floor
}

TEST(XpbdSoftBody, SceneBoxBecomesASoftBodyWithSurfels) {
  const std::string text = R"([simulation]
duration = 0.05
max_dt = 0.01

[[object]]
name = "block"
solver = "xpbd"
kind = "soft_body"
shape = "box"
center = [0.5, 0.5, 0.3]
size = [0.2, 0.1, 0.1]
resolution = [5, 3, 3]
density = 500
youngs_modulus = 5e4
poisson_ratio = 0.4
color = [0.2, 0.8, 0.3]
)";
  test::SceneWorld w(text);
  XpbdSolver& s = w.solver<XpbdSolver>("xpbd");
  EXPECT_EQ(s.particle_count(), 45u);
  EXPECT_EQ(s.model().set("neo_hookean").size(), 6 * 4 * 2 * 2);
  w.world->advance_to(0.05);
  GaussianCloud g;
  s.append_gaussians(g);
  EXPECT_EQ(g.count, s.model().triangles.size());
  EXPECT_EQ(g.count, size_t(2 * (4 * 2 + 4 * 2 + 2 * 2) * 2));
  StateFrame frame;
  s.append_state(frame);
  ASSERT_EQ(frame.objects.size(), 1u);
  EXPECT_EQ(frame.objects[0].tets.size(), 4 * s.model().tets.size());
  EXPECT_EQ(frame.objects[0].triangles.size(), 3 * s.model().triangles.size());
}

}  // namespace
}  // namespace splatsim

namespace splatsim {
namespace {

// Confined compression of a Neo-Hookean cube by 10 %: bottom and top faces held (kinematic), the
// four sides against slip walls, so the exact state is homogeneous, F = diag(1, 1, 0.9). For the
// stable Neo-Hookean energy mu/2 |F|^2 + lambda/2 (J - gamma)^2, gamma = 1 + mu/lambda, the stress
// is P = mu F + lambda (J - gamma) J F^-T, so P_zz = (mu + lambda)(s - 1) and the top face carries
// |F_z| = 0.1 (mu + lambda) A0. The XPBD force is sum grad C lambda / h^2 on the top particles.
TEST(XpbdSoftBody, NeoHookeanCubeCompressedTenPercentCarriesTheAnalyticForce) {
  const double E = 1e4, nu = 0.3, L = 0.1, s = 0.9;
  const double mu = E / (2 * (1 + nu)), lam = E * nu / ((1 + nu) * (1 - 2 * nu));
  const double expected = (1 - s) * (mu + lam) * L * L;
  XpbdModel m;
  const int res[3] = {5, 5, 5};
  SoftBodyParams p;
  p.youngs_modulus = E;
  p.poisson_ratio = nu;
  p.thickness = 1e-9;
  add_soft_body(m, "cube", {0.5, 0.5, L / 2}, {L, L, L}, res, p, {1, 1, 1}, 0.9);
  std::vector<int> top;
  std::vector<double> z0;
  for (int i = 0; i < m.particle_count(); ++i) {
    const double z = m.x[size_t(i)][2];
    z0.push_back(z);
    if (z < 1e-12 || z > L - 1e-12) m.inv_mass[size_t(i)] = 0;  // held faces
    if (z > L - 1e-12) top.push_back(i);
    m.x[size_t(i)][2] = z > L - 1e-12 ? s * L : z * (1 - 0.5 * (1 - s));  // top at 90 %, the interior halfway
  }
  XpbdSettings st;
  st.substeps = 10;
  st.damping = 20;
  Domain d;
  d.min = {0.5 - L / 2, 0.5 - L / 2, -1};
  d.max = {0.5 + L / 2, 0.5 + L / 2, 1};
  XpbdSolver solver(st, {0, 0, 0}, d, XpbdModel(m));
  StepContext ctx;
  ctx.dt = 1e-3;
  for (int k = 0; k < 600; ++k) solver.project(ctx);  // 0.6 s: settles (1.5e-2 off after 0.4 s, 1.5e-3 after 0.6 s)
  const std::vector<Vec3d> f = solver.constraint_forces();
  double fz = 0;
  for (int i : top) fz += f[size_t(i)][2];
  // The interior reached the homogeneous state.
  const std::vector<Vec3d> x = solver.positions();
  double worst = 0;
  for (int i = 0; i < m.particle_count(); ++i)
    worst = std::max(worst, std::fabs(x[size_t(i)][2] - s * z0[size_t(i)]));
  std::printf("confined compression 10 %%: top force %.4f N, analytic %.4f N (error %.2e), worst |z - s z0| %.2e m\n", fz,
              expected, (fz - expected) / expected, worst);
  EXPECT_NEAR(fz, expected, 0.05 * expected);
  EXPECT_LT(worst, 1e-4);
}

}  // namespace
}  // namespace splatsim

namespace splatsim {
namespace {

// A closed mesh (the low-resolution Stanford bunny, scaled to ~0.2 m) becomes a soft body: the
// lattice cells whose centres are inside its SDF, six tets each; the tets' volume approximates the
// mesh's (voxelised at ~1.4 cm), and with poisson_ratio = 0.5 the bunny keeps it through a drop.
TEST(XpbdSoftBody, ClosedMeshIsCutOutOfTheLatticeAndKeepsItsVolume) {
  const std::string text = R"([simulation]
duration = 0.4
max_dt = 0.005

[domain]
min = [-0.3, -0.3, 0]
max = [0.3, 0.3, 0.5]

[xpbd]
substeps = 10
damping = 2

[[object]]
name = "bunny"
solver = "xpbd"
kind = "soft_body"
shape = "mesh"
file = ")" + std::string(SPLATSIM_SHARED_DIR) + R"(/data/meshes/bullet3_bunny_lowres.obj"
scale = 0.1
center = [0, 0, 0.15]
resolution = [8, 11, 15]
youngs_modulus = 3e4
poisson_ratio = 0.5
thickness = 0.002
)";
  test::SceneWorld w(text);
  XpbdSolver& s = w.solver<XpbdSolver>("xpbd");
  const XpbdModel& m = s.model();
  const double v_mesh = std::fabs(mesh_volume(w.assets.object_meshes[0]->mesh));
  const double v0 = total_volume(m, m.x);
  std::printf("bunny: %d particles, %zu tets, %zu surface triangles, tet volume %.3e m^3, mesh %.3e m^3\n",
              m.particle_count(), m.tets.size(), m.triangles.size(), v0, v_mesh);
  EXPECT_GT(m.tets.size(), 300u);
  EXPECT_NEAR(v0, v_mesh, 0.2 * v_mesh);  // a lattice of ~1.4 cm cells cut by cell centres
  w.world->advance_to(0.4);                // falls 0.05 m onto the floor and squashes
  const std::vector<Vec3d> x = s.positions();
  double lowest = 1;
  for (const Vec3d& p : x) lowest = std::min(lowest, p[2]);
  EXPECT_LT(lowest, 0.0021);  // it reached the floor
  EXPECT_NEAR(total_volume(m, x), v0, 0.01 * v0);
}

}  // namespace
}  // namespace splatsim
