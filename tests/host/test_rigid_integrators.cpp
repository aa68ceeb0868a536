// Rigid-body time integration (SPEC §5.1, issue 5): LDL^T / LTDL factorisations, the
// integrators (explicit / semi-implicit Euler, implicit-fast, RK4) against analytic free fall
// and MuJoCo 2.2.2's mj_step trajectories (mjINT_EULER, mjINT_RK4), energy conservation, and
// stiff-PD stability cases.
#include <gtest/gtest.h>

#include "support/mujoco_reference.hpp"
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "rigid/dynamics.hpp"
#include "rigid/integrator.hpp"
#include "kernels/rigid/ldlt.hpp"
#include "rigid/mjcf_loader.hpp"

using namespace splatsim::rigid;
using splatsim::test::Mj;

namespace {

const std::string kRobots = std::string(SPLATSIM_SHARED_DIR) + "/data/robots/";

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string p = ::testing::TempDir() + "/" + name;
  FILE* f = std::fopen(p.c_str(), "w");
  std::fputs(text.c_str(), f);
  std::fclose(f);
  return p;
}

// Steps both engines from (q, v) for `steps` steps; returns the largest absolute difference
// in qpos and qvel over the trajectory.
double compare_trajectory(ArticulationIntegrator& integ, Mj& mj, std::vector<double> q, std::vector<double> v,
                          int steps) {
  const int nq = static_cast<int>(q.size()), nv = static_cast<int>(v.size());
  EXPECT_EQ(nq, mj.m->nq);
  EXPECT_EQ(nv, mj.m->nv);
  mj_resetData(mj.m, mj.d);
  for (int i = 0; i < nq; ++i) mj.d->qpos[i] = q[i];
  for (int i = 0; i < nv; ++i) mj.d->qvel[i] = v[i];
  double worst = 0;
  for (int s = 0; s < steps; ++s) {
    EXPECT_TRUE(integ.step(q, v));
    mj_step(mj.m, mj.d);
    EXPECT_EQ(mj.d->nefc, 0);
    for (int i = 0; i < nq; ++i) worst = std::max(worst, std::abs(q[i] - mj.d->qpos[i]));
    for (int i = 0; i < nv; ++i) worst = std::max(worst, std::abs(v[i] - mj.d->qvel[i]));
  }
  return worst;
}

void random_state(const ArticulationModel& m, std::mt19937_64& rng, std::vector<double>& q, std::vector<double>& v,
                  double vscale = 1) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, 1);
  q = m.qpos0;
  v.assign(m.nv, 0);
  for (const Link& L : m.links) {
    if (L.type == JointType::Hinge) q[L.qadr] = M_PI * u(rng);
    if (L.type == JointType::Slide) q[L.qadr] = 0.05 * u(rng);
    if (L.type == JointType::Ball) {
      double n = 0, w[4];
      for (double& x : w) { x = g(rng); n += x * x; }
      for (int k = 0; k < 4; ++k) q[L.qadr + k] = w[k] / std::sqrt(n);
    }
  }
  for (double& x : v) x = vscale * u(rng);
}

// A chain of `masses.size()` hinges about y hanging along -z, links 0.1 m long, each a
// capsule-like mass at the link's middle with the inertia of a 0.1 m rod.
ArticulationModel hinge_chain(const std::vector<double>& masses, double dt) {
  ArticulationModel m;
  m.name = "chain";
  m.body_names.push_back("world");
  m.body_link.push_back(-1);
  for (std::size_t i = 0; i < masses.size(); ++i) {
    Link L;
    L.parent = static_cast<int>(i) - 1;
    L.body = static_cast<int>(i) + 1;
    L.type = JointType::Hinge;
    L.pos = V3{{0, 0, i == 0 ? 0.0 : -0.1}};
    L.axis = V3{{0, 1, 0}};
    L.mass = masses[i];
    L.com = V3{{0, 0, -0.05}};
    const double Ixx = masses[i] * (0.01 / 12 + 0.01 * 0.01 / 4), Izz = masses[i] * 0.01 * 0.01 / 2;
    L.inertia(0, 0) = Ixx;
    L.inertia(1, 1) = Ixx;
    L.inertia(2, 2) = Izz;
    m.links.push_back(L);
    m.link_names.push_back("j" + std::to_string(i));
    m.body_names.push_back("b" + std::to_string(i));
    m.body_link.push_back(static_cast<int>(i));
  }
  m.finalize_addresses();
  m.timestep = dt;
  return m;
}

bool finite_and_below(const std::vector<double>& v, double bound) {
  for (double x : v)
    if (!std::isfinite(x) || std::abs(x) > bound) return false;
  return true;
}

}  // namespace

TEST(RigidIntegrators, LdltAndLtdlSolveMassMatrices) {
  const ArticulationModel m = load_mjcf(kRobots + "mujoco_humanoid/humanoid.xml").model;
  ArticulationIntegrator integ(m);
  const std::vector<int>& par = integ.dof_parent();
  ASSERT_EQ(static_cast<int>(par.size()), m.nv);
  for (int d = 0; d < m.nv; ++d) EXPECT_LT(par[d], d);
  EXPECT_EQ(par[0], -1);
  for (int d = 1; d < 6; ++d) EXPECT_EQ(par[d], d - 1);  // free joint dofs chain
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  double worst_dense = 0, worst_sparse = 0;
  const int nv = m.nv;
  for (int t = 0; t < 10; ++t) {
    std::vector<double> q, v;
    random_state(m, rng, q, v);
    const std::vector<double> M = mass_matrix(m, q);
    // Sparsity: M(k, i) != 0 only for i an ancestor of k (or k of i).
    for (int k = 0; k < nv; ++k)
      for (int i = 0; i < k; ++i) {
        bool anc = false;
        for (int j = par[k]; j >= 0; j = par[j]) anc |= j == i;
        if (!anc) EXPECT_EQ(M[k * nv + i], 0.0);
      }
    std::vector<double> b(nv), xd, xs, Ad(M), As(M);
    for (double& x : b) x = u(rng);
    xd = b;
    xs = b;
    ASSERT_TRUE(ldlt_factor(Ad.data(), nv));
    ldlt_solve(Ad.data(), nv, xd.data());
    ASSERT_TRUE(ltdl_factor(As.data(), nv, par.data()));
    ltdl_solve(As.data(), nv, par.data(), xs.data());
    double rd = 0, rs = 0, bn = 0;
    for (int i = 0; i < nv; ++i) {
      double sd = 0, ss = 0;
      for (int j = 0; j < nv; ++j) { sd += M[i * nv + j] * xd[j]; ss += M[i * nv + j] * xs[j]; }
      rd = std::max(rd, std::abs(sd - b[i]));
      rs = std::max(rs, std::abs(ss - b[i]));
      bn = std::max(bn, std::abs(b[i]));
    }
    worst_dense = std::max(worst_dense, rd / bn);
    worst_sparse = std::max(worst_sparse, rs / bn);
  }
  std::printf("humanoid M x = b residual (relative, max over 10): dense LDLT %.3e  sparse LTDL %.3e\n", worst_dense,
              worst_sparse);
  EXPECT_LT(worst_dense, 1e-10);
  EXPECT_LT(worst_sparse, 1e-10);
  // Not positive definite -> false.
  double A[4] = {1, 2, 2, 1};
  EXPECT_FALSE(ldlt_factor(A, 2));
  double B[4] = {1, 2, 2, 1};
  const int p2[2] = {-1, 0};
  EXPECT_FALSE(ltdl_factor(B, 2, p2));
}

namespace {
const char* kFreeBody =
    "<mujoco><option timestep='0.001'/><worldbody>"
    "<body name='b' pos='0.1 -0.2 1.5' quat='0.9 0.1 0.3 -0.2'><freejoint/>"
    "<inertial pos='0 0 0' mass='2' diaginertia='0.1 0.2 0.3'/></body>"
    "</worldbody></mujoco>";
}

TEST(RigidIntegrators, FreeFallMatchesParabolaAndMujoco) {
  const std::string path = write_temp("free_body.xml", kFreeBody);
  const ArticulationModel m = load_mjcf(path).model;
  ASSERT_EQ(m.nq, 7);
  ASSERT_EQ(m.nv, 6);
  Mj mj(path);
  ASSERT_NE(mj.m, nullptr);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(m.qpos0[i], mj.m->qpos0[i], 1e-12);
  const std::vector<double> q0 = m.qpos0, v0 = {1.0, 0.5, 3.0, 0.3, -2.0, 5.0};
  const double dt = 0.001, g = 9.81;
  const int steps = 1000;
  double worst_mj[2] = {0, 0}, worst_analytic[2] = {0, 0};
  const Integrator kinds[2] = {Integrator::SemiImplicitEuler, Integrator::RK4};
  const int mjkinds[2] = {mjINT_EULER, mjINT_RK4};
  for (int k = 0; k < 2; ++k) {
    ArticulationIntegrator integ(m, kinds[k]);
    EXPECT_EQ(integ.dt, dt);
    mj.m->opt.integrator = mjkinds[k];
    worst_mj[k] = compare_trajectory(integ, mj, q0, v0, steps);
    // Position against the parabola: exact for RK4; semi-implicit Euler's discrete solution is
    // z_n = z0 + vz t_n - g dt^2 n (n + 1) / 2.
    std::vector<double> q = q0, v = v0;
    for (int s = 1; s <= steps; ++s) {
      integ.step(q, v);
      const double t = s * dt;
      const double drop = kinds[k] == Integrator::RK4 ? 0.5 * g * t * t : 0.5 * g * dt * dt * s * (s + 1.0);
      const double ref[3] = {q0[0] + v0[0] * t, q0[1] + v0[1] * t, q0[2] + v0[2] * t - drop};
      for (int i = 0; i < 3; ++i) worst_analytic[k] = std::max(worst_analytic[k], std::abs(q[i] - ref[i]));
      worst_analytic[k] = std::max(worst_analytic[k], std::abs(v[2] - (v0[2] - g * t)));
    }
  }
  std::printf("free fall 1 s, dt 1 ms: |semi-implicit Euler - mjINT_EULER| %.3e  |RK4 - mjINT_RK4| %.3e\n", worst_mj[0],
              worst_mj[1]);
  std::printf("free fall vs analytic parabola: Euler (discrete form) %.3e  RK4 %.3e\n", worst_analytic[0],
              worst_analytic[1]);
  EXPECT_LT(worst_mj[0], 1e-6);
  EXPECT_LT(worst_mj[1], 1e-6);
  EXPECT_LT(worst_analytic[0], 1e-9);
  EXPECT_LT(worst_analytic[1], 1e-9);
}

TEST(RigidIntegrators, ExternalForceCancelsGravity) {
  const ArticulationModel m = load_mjcf(write_temp("free_body2.xml", kFreeBody)).model;
  ArticulationIntegrator integ(m, Integrator::ImplicitFast);
  // fext is in the link frame: the world force (0, 0, m g) rotated into the body.
  const auto st = forward_kinematics(m, m.qpos0);
  const V3 fl = mtv(st[0].Rw, V3{{0, 0, 2 * 9.81}});
  for (int k = 0; k < 3; ++k) integ.fext[3 + k] = fl[k];
  std::vector<double> q = m.qpos0, v(6, 0.0);
  for (int s = 0; s < 1000; ++s) integ.step(q, v);
  double worst = 0;
  for (int i = 0; i < 7; ++i) worst = std::max(worst, std::abs(q[i] - m.qpos0[i]));
  std::printf("free body with fext = -m g for 1 s: pose change %.3e\n", worst);
  EXPECT_LT(worst, 1e-12);
}

TEST(RigidIntegrators, DampedPendulumMatchesMujoco) {
  const std::string path = kRobots + "mujoco_pendulum_chains/damped_pendulum.xml";
  const ArticulationModel m = load_mjcf(path).model;
  Mj mj(path);
  ASSERT_NE(mj.m, nullptr);
  // Frictionloss is a constraint (solver), not part of the smooth dynamics here: zero it in
  // MuJoCo, and keep contacts out of the comparison.
  for (int i = 0; i < mj.m->nv; ++i) mj.m->dof_frictionloss[i] = 0;
  mj.m->opt.disableflags |= mjDSBL_CONTACT;
  for (int i = 0; i < m.nv; ++i) ASSERT_NEAR(mj.m->dof_damping[i], 0.01, 0);
  std::mt19937_64 rng(11);
  std::vector<double> q, v;
  random_state(m, rng, q, v, 2.0);
  const int steps = static_cast<int>(std::lround(1.0 / m.timestep));
  ArticulationIntegrator rk4(m, Integrator::RK4);
  mj.m->opt.integrator = mjINT_RK4;
  const double e_rk4 = compare_trajectory(rk4, mj, q, v, steps);
  ArticulationIntegrator eul(m, Integrator::SemiImplicitEuler);
  eul.euler_implicit_damping = true;
  mj.m->opt.integrator = mjINT_EULER;
  const double e_eul = compare_trajectory(eul, mj, q, v, steps);
  eul.dense = true;
  const double e_eul_dense = compare_trajectory(eul, mj, q, v, steps);
  std::printf("damped pendulum 1 s, dt %g: |RK4 - mjINT_RK4| %.3e  |Euler(implicit damping) - mjINT_EULER| %.3e "
              "(dense LDLT %.3e)\n",
              m.timestep, e_rk4, e_eul, e_eul_dense);
  EXPECT_LT(e_rk4, 1e-6);
  EXPECT_LT(e_eul, 1e-6);
  EXPECT_LT(e_eul_dense, 1e-6);
}

TEST(RigidIntegrators, AcrobotRk4MatchesMujoco) {
  const std::string path = kRobots + "dm_control_acrobot/acrobot.xml";
  ArticulationModel m = load_mjcf(path).model;
  for (Link& L : m.links) L.damping = 0;
  Mj mj(path);
  ASSERT_NE(mj.m, nullptr);
  for (int i = 0; i < mj.m->nv; ++i) mj.m->dof_damping[i] = 0;
  mj.m->opt.integrator = mjINT_RK4;
  std::mt19937_64 rng(5);
  double worst = 0;
  for (int t = 0; t < 3; ++t) {
    std::vector<double> q, v;
    random_state(m, rng, q, v, 3.0);
    ArticulationIntegrator rk4(m, Integrator::RK4);
    worst = std::max(worst, compare_trajectory(rk4, mj, q, v, static_cast<int>(std::lround(1.0 / m.timestep))));
  }
  std::printf("acrobot (damping 0) 1 s, dt %g, 3 starts: |RK4 - mjINT_RK4| %.3e\n", m.timestep, worst);
  EXPECT_LT(worst, 1e-6);
}

TEST(RigidIntegrators, ConservativeDoublePendulumEnergy) {
  ArticulationModel m = load_mjcf(kRobots + "dm_control_acrobot/acrobot.xml").model;
  for (Link& L : m.links) L.damping = 0;
  const std::vector<double> q0 = {1.2, -0.7}, v0 = {0.5, -1.0};
  // Total energy measured from the lowest configuration (both arms hanging down).
  const double vmin = potential_energy(m, {M_PI, 0.0});
  const double e0 = kinetic_energy(m, q0, v0) + potential_energy(m, q0);
  const double total = e0 - vmin;
  ASSERT_GT(total, 1.0);
  double drift[2] = {0, 0};
  const Integrator kinds[2] = {Integrator::RK4, Integrator::SemiImplicitEuler};
  for (int k = 0; k < 2; ++k) {
    ArticulationIntegrator integ(m, kinds[k]);
    integ.dt = 1e-3;
    std::vector<double> q = q0, v = v0;
    for (int s = 0; s < 10000; ++s) {
      ASSERT_TRUE(integ.step(q, v));
      if (s % 10 == 9)
        drift[k] = std::max(drift[k], std::abs(kinetic_energy(m, q, v) + potential_energy(m, q) - e0) / total);
    }
  }
  std::printf("conservative double pendulum, 10 s at 1 ms, total energy %.4f J: max |dE|/E  RK4 %.3e  symplectic "
              "Euler %.3e\n",
              total, drift[0], drift[1]);
  EXPECT_LT(drift[0], 1e-4);
  EXPECT_LT(drift[1], 1e-1);  // symplectic: bounded O(dt) oscillation
}

TEST(RigidIntegrators, StiffPdChainImplicitFastBoundedEulerDiverges) {
  const ArticulationModel m = hinge_chain(std::vector<double>(50, 0.1), 0.01);
  ASSERT_EQ(m.nv, 50);
  std::mt19937_64 rng(3);
  // Random start within +-0.5 rad per joint. (Implicit-fast linearises only the damping,
  // stiffness and PD terms; the Coriolis terms stay explicit, as in MuJoCo's implicitfast. This
  // chain stays bounded from +-1 rad and blows up from +-2 rad at dt = 10 ms.)
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::vector<double> qstart(50);
  for (double& x : qstart) x = u(rng);
  const int steps = 500;  // 5 s
  double vmax[3] = {0, 0, 0};
  int diverged_at[3] = {-1, -1, -1};
  double qfinal_implicit = 0;
  const Integrator kinds[3] = {Integrator::ImplicitFast, Integrator::ExplicitEuler, Integrator::SemiImplicitEuler};
  for (int k = 0; k < 3; ++k) {
    ArticulationIntegrator integ(m, kinds[k]);
    for (PdController& p : integ.pd) { p.kp = 1e4; p.kd = 1; }
    std::vector<double> q = qstart, v(50, 0.0);
    for (int s = 0; s < steps; ++s) {
      const bool ok = integ.step(q, v);
      if (!ok || !finite_and_below(v, 1e6) || !finite_and_below(q, 1e12)) { diverged_at[k] = s; break; }
      for (double x : v) vmax[k] = std::max(vmax[k], std::abs(x));
    }
    if (k == 0)
      for (double x : q) qfinal_implicit = std::max(qfinal_implicit, std::abs(x));
  }
  std::printf("50-link chain, kp 1e4 kd 1, dt 10 ms, 5 s: implicit-fast max|qvel| %.3e final max|q| %.3e; explicit "
              "Euler diverged at step %d, semi-implicit Euler at step %d\n",
              vmax[0], qfinal_implicit, diverged_at[1], diverged_at[2]);
  EXPECT_EQ(diverged_at[0], -1);
  EXPECT_LT(vmax[0], 100.0);
  EXPECT_LT(qfinal_implicit, 0.05);
  EXPECT_GE(diverged_at[1], 0);
  EXPECT_GE(diverged_at[2], 0);
}

TEST(RigidIntegrators, HeavyLinkMassRatio1000Stable) {
  // Mass ratio 1000:1 between a link and its child (and the reverse), stiff PD on every joint,
  // implicit-fast at dt = 10 ms for 5 s: finite, bounded, and the total energy (kinetic +
  // gravity + PD springs) never exceeds its value after the first step (the scheme dissipates).
  for (int order = 0; order < 2; ++order) {
    const std::vector<double> masses = order == 0 ? std::vector<double>{100.0, 0.1, 0.1}
                                                  : std::vector<double>{0.1, 100.0, 0.1};
    const ArticulationModel m = hinge_chain(masses, 0.01);
    ArticulationIntegrator integ(m, Integrator::ImplicitFast);
    for (PdController& p : integ.pd) { p.kp = 1e4; p.kd = 1; }
    auto energy = [&](const std::vector<double>& q, const std::vector<double>& v) {
      double e = kinetic_energy(m, q, v) + potential_energy(m, q);
      for (double x : q) e += 0.5 * 1e4 * x * x;
      return e;
    };
    std::vector<double> q = {0.4, -0.8, 1.1}, v = {1.0, -2.0, 3.0};
    double vmax = 0, qmax = 0, e1 = 0, emax_later = -1e300;
    bool ok = true;
    for (int s = 0; s < 500 && ok; ++s) {
      ok = integ.step(q, v) && finite_and_below(v, 1e6);
      for (double x : v) vmax = std::max(vmax, std::abs(x));
      for (double x : q) qmax = std::max(qmax, std::abs(x));
      if (s == 0) e1 = energy(q, v);
      else emax_later = std::max(emax_later, energy(q, v));
    }
    const double efinal = energy(q, v);
    std::printf("heavy link (masses %g %g %g), implicit-fast, dt 10 ms, 5 s: max|qvel| %.3e max|q| %.3e energy after "
                "step 1 %.4g J, max later %.4g J, final %.4g J\n",
                masses[0], masses[1], masses[2], vmax, qmax, e1, emax_later, efinal);
    EXPECT_TRUE(ok);
    EXPECT_LT(vmax, 1e3);
    EXPECT_LT(qmax, 1.2);
    EXPECT_LE(emax_later, e1 * (1 + 1e-9));
    EXPECT_LT(efinal, 0.5 * e1);
  }
}

TEST(RigidIntegrators, PdControllerMatchesMujocoActuators) {
  // PdController against MuJoCo's position (kp) and velocity (kv) actuators, both explicit
  // forces in mjINT_EULER / mjINT_RK4.
  const std::string path = write_temp("pd_arm.xml",
      "<mujoco><option timestep='0.002'/><worldbody>"
      "<body name='a' pos='0 0 1'><joint name='j0' type='hinge' axis='0 1 0' damping='0.1'/>"
      "<inertial pos='0 0 -0.25' mass='1.5' diaginertia='0.03 0.03 0.002'/>"
      "<body name='b' pos='0 0 -0.5'><joint name='j1' type='hinge' axis='1 0 0'/>"
      "<inertial pos='0 0.05 -0.2' mass='0.7' diaginertia='0.012 0.01 0.004'/></body></body>"
      "</worldbody><actuator><position joint='j0' kp='40'/><position joint='j1' kp='25'/>"
      "<velocity joint='j0' kv='3'/><velocity joint='j1' kv='0.5'/></actuator></mujoco>");
  const ArticulationModel m = load_mjcf(path).model;
  Mj mj(path);
  ASSERT_NE(mj.m, nullptr);
  ASSERT_EQ(mj.m->nu, 4);
  const double target[2] = {0.7, -0.4}, vtarget[2] = {0.2, -0.1};
  double worst[2] = {0, 0};
  const Integrator kinds[2] = {Integrator::SemiImplicitEuler, Integrator::RK4};
  const int mjkinds[2] = {mjINT_EULER, mjINT_RK4};
  for (int k = 0; k < 2; ++k) {
    ArticulationIntegrator integ(m, kinds[k]);
    integ.euler_implicit_damping = true;  // MuJoCo's Euler: joint damping implicit
    integ.pd[0] = PdController{target[0], vtarget[0], 40, 3};
    integ.pd[1] = PdController{target[1], vtarget[1], 25, 0.5};
    mj.m->opt.integrator = mjkinds[k];
    mj_resetData(mj.m, mj.d);
    std::vector<double> q = {-0.3, 0.5}, v = {1.0, -0.5};
    for (int i = 0; i < 2; ++i) {
      mj.d->qpos[i] = q[i];
      mj.d->qvel[i] = v[i];
      mj.d->ctrl[i] = target[i];
      mj.d->ctrl[2 + i] = vtarget[i];
    }
    for (int s = 0; s < 500; ++s) {
      ASSERT_TRUE(integ.step(q, v));
      mj_step(mj.m, mj.d);
      for (int i = 0; i < 2; ++i)
        worst[k] = std::max({worst[k], std::abs(q[i] - mj.d->qpos[i]), std::abs(v[i] - mj.d->qvel[i])});
    }
  }
  std::printf("PD arm 1 s vs MuJoCo position+velocity actuators: Euler %.3e  RK4 %.3e\n", worst[0], worst[1]);
  EXPECT_LT(worst[0], 1e-6);
  EXPECT_LT(worst[1], 1e-6);
}
