// Rigid-body dynamics against MuJoCo 2.2.2 on the same MJCF files (SPEC §5.1, issue 5):
// FK body poses (xpos/xquat), M(q) (mj_fullM of qM) and the bias qfrc_bias, at random
// configurations and velocities, to 1e-9 relative.
#include <gtest/gtest.h>

#include "support/mujoco_reference.hpp"
#include <mujoco/mujoco.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "rigid/dynamics.hpp"
#include "rigid/mjcf_loader.hpp"

using namespace splatsim::rigid;
using splatsim::test::Mj;
using splatsim::test::rel;

namespace {

const std::string kRobots = std::string(SPLATSIM_SHARED_DIR) + "/data/robots/";

void random_state(const ArticulationModel& m, std::mt19937_64& rng, std::vector<double>& q, std::vector<double>& v) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, 1);
  q = m.qpos0;
  v.assign(m.nv, 0);
  for (const Link& L : m.links) {
    switch (L.type) {
      case JointType::Hinge:
      case JointType::Slide: {
        const double lo = L.limited ? L.range[0] : -M_PI, hi = L.limited ? L.range[1] : M_PI;
        q[L.qadr] = lo + (hi - lo) * 0.5 * (u(rng) + 1);
        break;
      }
      case JointType::Ball:
      case JointType::Free: {
        const int o = L.type == JointType::Free ? 3 : 0;
        if (o) for (int k = 0; k < 3; ++k) q[L.qadr + k] = u(rng);
        double n = 0, w[4];
        for (double& x : w) { x = g(rng); n += x * x; }
        for (int k = 0; k < 4; ++k) q[L.qadr + o + k] = w[k] / std::sqrt(n);
        break;
      }
      default: break;
    }
  }
  for (double& x : v) x = 2 * u(rng);
}

struct Worst {
  double fk = 0, M = 0, h = 0;
};

Worst compare(const std::string& file, int trials, unsigned seed) {
  const std::string path = kRobots + file;
  const ArticulationModel model = load_mjcf(path).model;
  Mj mj(path);
  Worst w;
  if (!mj.m) return {1, 1, 1};
  EXPECT_EQ(model.nq, mj.m->nq);
  EXPECT_EQ(model.nv, mj.m->nv);
  EXPECT_EQ(model.nbodies(), mj.m->nbody);
  if (model.nq != mj.m->nq || model.nv != mj.m->nv || model.nbodies() != mj.m->nbody) return {1, 1, 1};
  for (int b = 1; b < model.nbodies(); ++b) {
    const Link& L = model.links[model.body_link[b]];
    EXPECT_NEAR(L.mass, mj.m->body_mass[b], 1e-12 * std::max(1.0, L.mass)) << file << " body " << model.body_names[b];
  }
  for (int i = 0; i < model.nq; ++i) EXPECT_NEAR(model.qpos0[i], mj.m->qpos0[i], 1e-12) << file << " qpos0 " << i;
  std::mt19937_64 rng(seed);
  const int nv = model.nv;
  std::vector<double> q, v, Mref(static_cast<std::size_t>(nv) * nv);
  for (int t = 0; t < trials; ++t) {
    random_state(model, rng, q, v);
    for (int i = 0; i < model.nq; ++i) mj.d->qpos[i] = q[i];
    for (int i = 0; i < nv; ++i) mj.d->qvel[i] = v[i];
    mj_forward(mj.m, mj.d);
    mj_fullM(mj.m, Mref.data(), mj.d->qM);
    const std::vector<double> href(mj.d->qfrc_bias, mj.d->qfrc_bias + nv);
    const auto st = forward_kinematics(model, q);
    std::vector<double> fk, fkref;
    for (int b = 1; b < model.nbodies(); ++b) {
      V3 p;
      double qu[4];
      body_pose(model, st, b, p, qu);
      const double* mq = mj.d->xquat + 4 * b;
      const double s = (qu[0] * mq[0] + qu[1] * mq[1] + qu[2] * mq[2] + qu[3] * mq[3]) < 0 ? -1 : 1;
      for (int k = 0; k < 3; ++k) { fk.push_back(p[k]); fkref.push_back(mj.d->xpos[3 * b + k]); }
      for (int k = 0; k < 4; ++k) { fk.push_back(s * qu[k]); fkref.push_back(mq[k]); }
      const V3 c = body_com(model, st, b);
      for (int k = 0; k < 3; ++k) { fk.push_back(c[k]); fkref.push_back(mj.d->xipos[3 * b + k]); }
    }
    w.fk = std::max(w.fk, rel(fk, fkref));
    w.M = std::max(w.M, rel(mass_matrix(model, q), Mref));
    w.h = std::max(w.h, rel(bias_forces(model, q, v), href));
    // RNEA with an acceleration: tau = M qacc + h.
    std::vector<double> a(nv), tauref(href);
    for (double& x : a) x = std::uniform_real_distribution<double>(-1, 1)(rng);
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) tauref[i] += Mref[i * nv + j] * a[j];
    w.h = std::max(w.h, rel(inverse_dynamics(model, q, v, a), tauref));
  }
  std::printf("%s: worst relative error over %d states: FK %.3e  M %.3e  bias/RNEA %.3e\n", file.c_str(), trials, w.fk, w.M,
              w.h);
  return w;
}

}  // namespace

TEST(RigidMujoco, AcrobotMatchesMujoco) {
  const Worst w = compare("dm_control_acrobot/acrobot.xml", 20, 1);
  EXPECT_LT(w.fk, 1e-9);
  EXPECT_LT(w.M, 1e-9);
  EXPECT_LT(w.h, 1e-9);
}

TEST(RigidMujoco, HumanoidMatchesMujoco) {
  const Worst w = compare("mujoco_humanoid/humanoid.xml", 20, 2);
  EXPECT_LT(w.fk, 1e-9);
  EXPECT_LT(w.M, 1e-9);
  EXPECT_LT(w.h, 1e-9);
}

TEST(RigidMujoco, PendulumChainsMatchMujoco) {
  for (const char* f : {"mujoco_pendulum_chains/damped_pendulum.xml", "mujoco_pendulum_chains/doc_static_pendulum.xml"}) {
    const Worst w = compare(f, 10, 3);
    EXPECT_LT(w.fk, 1e-9) << f;
    EXPECT_LT(w.M, 1e-9) << f;
    EXPECT_LT(w.h, 1e-9) << f;
  }
}

TEST(RigidMujoco, HumanoidModelShape) {
  const auto r = load_mjcf(kRobots + "mujoco_humanoid/humanoid.xml");
  const ArticulationModel& m = r.model;
  EXPECT_EQ(m.nq, 28);
  EXPECT_EQ(m.nv, 27);
  EXPECT_EQ(m.links[0].type, JointType::Free);
  EXPECT_NEAR(m.timestep, 0.005, 0);
  const int knee = m.link_index("knee_right");
  ASSERT_GE(knee, 0);
  EXPECT_NEAR(m.links[knee].range[0], -160 * M_PI / 180, 1e-15);
  EXPECT_NEAR(m.links[knee].armature, 0.01, 0);
  EXPECT_TRUE(m.links[knee].limited);
}

TEST(RigidMujoco, MalformedFilesThrowInputError) {
  const std::string dir = ::testing::TempDir();
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string p = dir + "/" + name;
    FILE* f = std::fopen(p.c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
    return p;
  };
  EXPECT_THROW(load_mjcf(dir + "/does_not_exist.xml"), splatsim::InputError);
  EXPECT_THROW(load_mjcf(write("bad1.xml", "<mujoco><worldbody><body><joint type='screw'/></body></worldbody></mujoco>")),
               splatsim::InputError);
  EXPECT_THROW(load_mjcf(write("bad2.xml", "<mujoco><worldbody><body pos='1 2'/></worldbody></mujoco>")),
               splatsim::InputError);
  EXPECT_THROW(load_mjcf(write("bad3.xml", "<mujoco><include file='missing.xml'/><worldbody/></mujoco>")),
               splatsim::InputError);
  EXPECT_THROW(load_mjcf(write("bad4.xml", "<mujoco><worldbody><body>")), splatsim::InputError);
  try {
    load_mjcf(write("bad5.xml", "<mujoco>\n<worldbody>\n<body pos='x'/></worldbody></mujoco>"));
    FAIL();
  } catch (const splatsim::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
}

TEST(RigidMujoco, ActuatorsMatchMujoco) {
  // Joint, gear, control range and gains of every actuator, as MuJoCo compiles them.
  for (const std::string file : {"mujoco_humanoid/humanoid.xml", "dm_control_acrobot/acrobot.xml"}) {
    const std::string path = std::string(SPLATSIM_SHARED_DIR) + "/data/robots/" + file;
    const splatsim::rigid::ArticulationModel m = splatsim::rigid::load_mjcf(path).model;
    splatsim::test::Mj mj(path);
    ASSERT_NE(mj.m, nullptr);
    ASSERT_EQ(static_cast<int>(m.actuators.size()), mj.m->nu) << file;
    for (int i = 0; i < mj.m->nu; ++i) {
      const splatsim::rigid::Actuator& a = m.actuators[static_cast<std::size_t>(i)];
      const int jnt = mj.m->actuator_trnid[2 * i];
      EXPECT_EQ(m.link_names[static_cast<std::size_t>(a.link)], mj_id2name(mj.m, mjOBJ_JOINT, jnt)) << file << " " << i;
      EXPECT_EQ(a.gear, mj.m->actuator_gear[6 * i]);
      EXPECT_EQ(a.ctrllimited, mj.m->actuator_ctrllimited[i] != 0);
      if (a.ctrllimited) {
        EXPECT_EQ(a.ctrlrange[0], mj.m->actuator_ctrlrange[2 * i]);
        EXPECT_EQ(a.ctrlrange[1], mj.m->actuator_ctrlrange[2 * i + 1]);
      }
      EXPECT_EQ(a.type, splatsim::rigid::ActuatorType::Motor);
      EXPECT_EQ(mj.m->actuator_gainprm[mjNGAIN * i], 1.0);  // a motor: unit gain, no bias
    }
  }
}
