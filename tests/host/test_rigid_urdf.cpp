// URDF loader (issue 5): models from URDF files against MuJoCo 2.2.2 loading the same URDF
// (M(q) via mj_fullM and qfrc_bias at random states, 1e-9 relative), against the closed-form
// double-pendulum mass matrix, and the iiwa's joints, limits, masses and meshes.
// MuJoCo needs two edits, written to a temporary copy: Drake's weld to the undeclared link
// "world" is dropped (MuJoCo rejects it; a root link is welded to the world anyway), and the
// iiwa gets <mujoco><compiler meshdir discardvisual/> because MuJoCo strips mesh directories.
// MuJoCo fuses fixed joints (fusestatic) like this loader, so the inertias compared are the same.
#include <gtest/gtest.h>

#include "support/mujoco_reference.hpp"
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <Eigen/Dense>

#include "common/errors.hpp"
#include "rigid/dynamics.hpp"
#include "rigid/urdf_loader.hpp"

using namespace splatsim::rigid;
using splatsim::test::Mj;
using splatsim::test::rel;
namespace fs = std::filesystem;

namespace {

const std::string kRobots = std::string(SPLATSIM_SHARED_DIR) + "/data/robots/";
const std::string kAcrobot = kRobots + "drake_acrobot_urdf/Acrobot.urdf";
const std::string kIiwa = kRobots + "pybullet_kuka_iiwa/model.urdf";

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct TmpDir {  // per-process scratch directory, removed at exit
  fs::path d = fs::temp_directory_path() / ("splatsim_urdf_" + std::to_string(::getpid()));
  TmpDir() { fs::create_directories(d); }
  ~TmpDir() {
    std::error_code ec;
    fs::remove_all(d, ec);
  }
};

fs::path tmpdir() {
  static TmpDir t;
  return t.d;
}

std::string write(const std::string& name, const std::string& text) {
  const fs::path p = tmpdir() / name;
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
  return p.string();
}

// Relative difference of an inertia's principal moments from MuJoCo's body_inertia (3 values).
double principal_moments_error(const M3& inertia, const double* mj_moments) {
  Eigen::Matrix3d I;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) I(a, b) = inertia(a, b);
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
  std::vector<double> ours = {ev[2], ev[1], ev[0]}, ref(mj_moments, mj_moments + 3);
  std::sort(ref.rbegin(), ref.rend());
  return rel(ours, ref);
}

void random_state(const ArticulationModel& m, std::mt19937_64& rng, std::vector<double>& q, std::vector<double>& v) {
  std::uniform_real_distribution<double> u(-1, 1);
  q = m.qpos0;
  v.assign(m.nv, 0);
  std::normal_distribution<double> g(0, 1);
  for (const Link& L : m.links) {
    if (L.type == JointType::Free) {
      double n = 0, w[4];
      for (double& x : w) { x = g(rng); n += x * x; }
      for (int k = 0; k < 3; ++k) q[L.qadr + k] = u(rng);
      for (int k = 0; k < 4; ++k) q[L.qadr + 3 + k] = w[k] / std::sqrt(n);
      continue;
    }
    if (L.type != JointType::Hinge && L.type != JointType::Slide) continue;
    const double lo = L.limited ? L.range[0] : -M_PI, hi = L.limited ? L.range[1] : M_PI;
    q[L.qadr] = lo + (hi - lo) * 0.5 * (u(rng) + 1);
  }
  for (double& x : v) x = 2 * u(rng);
}

struct Worst {
  double M = 0, h = 0;
};

// Worst relative error of M(q) and the bias over `trials` random states vs MuJoCo on `mjfile`.
Worst compare(const ArticulationModel& model, const std::string& mjfile, int trials, unsigned seed) {
  Mj mj(mjfile);
  if (!mj.m) return {1, 1};
  EXPECT_EQ(model.nq, mj.m->nq);
  EXPECT_EQ(model.nv, mj.m->nv);
  if (model.nq != mj.m->nq || model.nv != mj.m->nv) return {1, 1};
  std::mt19937_64 rng(seed);
  const int nv = model.nv;
  Worst w;
  std::vector<double> q, v, Mref(static_cast<std::size_t>(nv) * nv);
  for (int t = 0; t < trials; ++t) {
    random_state(model, rng, q, v);
    for (int i = 0; i < model.nq; ++i) mj.d->qpos[i] = q[i];
    for (int i = 0; i < nv; ++i) mj.d->qvel[i] = v[i];
    mj_forward(mj.m, mj.d);
    mj_fullM(mj.m, Mref.data(), mj.d->qM);
    const std::vector<double> href(mj.d->qfrc_bias, mj.d->qfrc_bias + nv);
    w.M = std::max(w.M, rel(mass_matrix(model, q), Mref));
    w.h = std::max(w.h, rel(bias_forces(model, q, v), href));
  }
  std::printf("%s vs MuJoCo: worst relative error over %d states: M %.3e  bias %.3e\n", model.name.c_str(), trials, w.M,
              w.h);
  return w;
}

std::string acrobot_for_mujoco() {
  return write("acrobot_mj.urdf", std::regex_replace(slurp(kAcrobot), std::regex("<joint name=\"base_weld\"[^]*?</joint>"), ""));
}

std::string iiwa_for_mujoco() {
  std::string s = slurp(kIiwa);
  const auto i = s.find('>', s.find("<robot")) + 1;
  s.insert(i, "<mujoco><compiler meshdir=\"" + kRobots + "pybullet_kuka_iiwa/meshes/\" discardvisual=\"true\"/></mujoco>");
  return write("iiwa_mj.urdf", s);
}

}  // namespace

TEST(RigidUrdf, AcrobotMatchesMujocoAndClosedForm) {
  const UrdfLoadResult r = load_urdf(kAcrobot);
  const ArticulationModel& m = r.model;
  ASSERT_EQ(m.nq, 2);
  ASSERT_EQ(m.nv, 2);
  ASSERT_EQ(m.nlinks(), 2);
  for (const Link& L : m.links) {
    EXPECT_EQ(L.type, JointType::Hinge);
    EXPECT_FALSE(L.limited);  // continuous
    EXPECT_DOUBLE_EQ(L.damping, 0.1);
    EXPECT_DOUBLE_EQ(L.mass, 1.0);
  }
  EXPECT_EQ(m.link_names[0], "shoulder");
  EXPECT_EQ(m.link_names[1], "elbow");
  EXPECT_GE(m.body_index("lower_link"), 0);
  EXPECT_NE(std::find(r.unsupported.begin(), r.unsupported.end(), "transmission"), r.unsupported.end());
  const Worst w = compare(m, acrobot_for_mujoco(), 20, 1);
  EXPECT_LT(w.M, 1e-9);
  EXPECT_LT(w.h, 1e-9);
  // Closed form (both joints about y, COMs on the links' -z axes): I1 = 0.083, I2 = 0.33,
  // m1 = m2 = 1, l1 = 1, lc1 = 0.5, lc2 = 1.
  const double I1 = 0.083, I2 = 0.33, m1 = 1, m2 = 1, l1 = 1, lc1 = 0.5, lc2 = 1;
  std::mt19937_64 rng(7);
  double worst = 0;
  for (int t = 0; t < 20; ++t) {
    std::vector<double> q, v;
    random_state(m, rng, q, v);
    const double c2 = std::cos(q[1]);
    const std::vector<double> ref = {I1 + I2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2),
                                     I2 + m2 * (lc2 * lc2 + l1 * lc2 * c2), I2 + m2 * (lc2 * lc2 + l1 * lc2 * c2),
                                     I2 + m2 * lc2 * lc2};
    worst = std::max(worst, rel(mass_matrix(m, q), ref));
  }
  std::printf("Acrobot vs closed-form M(q): worst relative error %.3e\n", worst);
  EXPECT_LT(worst, 1e-12);
}

TEST(RigidUrdf, IiwaLoadsAndMatchesMujoco) {
  const UrdfLoadResult r = load_urdf(kIiwa);
  const ArticulationModel& m = r.model;
  ASSERT_EQ(m.nq, 7);
  ASSERT_EQ(m.nv, 7);
  const double lim[7] = {2.96705972839, 2.09439510239, 2.96705972839, 2.09439510239,
                         2.96705972839, 2.09439510239, 3.05432619099};
  double total = 0;
  for (int i = 0; i < 7; ++i) {
    const Link& L = m.links[i];
    EXPECT_EQ(L.type, JointType::Hinge);
    EXPECT_EQ(L.parent, i - 1);
    EXPECT_EQ(m.link_names[i], "lbr_iiwa_joint_" + std::to_string(i + 1));
    EXPECT_TRUE(L.limited);
    EXPECT_DOUBLE_EQ(L.range[0], -lim[i]);
    EXPECT_DOUBLE_EQ(L.range[1], lim[i]);
    EXPECT_DOUBLE_EQ(L.damping, 0.5);
    total += L.mass;
  }
  // Link masses in the file: 0 (link_0, welded to the world), 4, 4, 3, 2.7, 1.7, 1.8, 0.3.
  EXPECT_NEAR(total, 17.5, 1e-12);
  // Meshes: one visual (.obj) and one collision (.stl) per link, absolute and present.
  int meshes = 0;
  for (const UrdfGeom& g : r.geoms) {
    if (g.kind != UrdfGeom::Kind::Mesh) continue;
    ++meshes;
    EXPECT_TRUE(fs::path(g.filename).is_absolute()) << g.filename;
    EXPECT_TRUE(fs::exists(g.filename)) << g.filename;
  }
  EXPECT_EQ(meshes, 16);
  // M(q) symmetric positive definite at random q.
  std::mt19937_64 rng(3);
  for (int t = 0; t < 20; ++t) {
    std::vector<double> q, v;
    random_state(m, rng, q, v);
    std::vector<double> M = mass_matrix(m, q);
    double asym = 0;
    for (int i = 0; i < 7; ++i)
      for (int j = 0; j < 7; ++j) asym = std::max(asym, std::abs(M[i * 7 + j] - M[j * 7 + i]));
    EXPECT_LT(asym, 1e-14);
    for (int k = 0; k < 7; ++k) {  // Cholesky in place: every pivot > 0
      for (int j = 0; j < k; ++j) M[k * 7 + k] -= M[k * 7 + j] * M[k * 7 + j];
      ASSERT_GT(M[k * 7 + k], 0) << "state " << t << " pivot " << k;
      M[k * 7 + k] = std::sqrt(M[k * 7 + k]);
      for (int i = k + 1; i < 7; ++i) {
        for (int j = 0; j < k; ++j) M[i * 7 + k] -= M[i * 7 + j] * M[k * 7 + j];
        M[i * 7 + k] /= M[k * 7 + k];
      }
    }
  }
  const std::string mjf = iiwa_for_mujoco();
  {
    Mj mj(mjf);
    ASSERT_NE(mj.m, nullptr);
    EXPECT_NEAR(mj_getTotalmass(mj.m), total, 1e-12);
  }
  const Worst w = compare(m, mjf, 20, 2);
  EXPECT_LT(w.M, 1e-9);
  EXPECT_LT(w.h, 1e-9);
}

// Fixed-joint merging (with rotated joint and inertial frames), prismatic limits, package://
// and relative meshes, floating base: against MuJoCo (which fuses the fixed link too).
TEST(RigidUrdf, FixedMergePrismaticFloatingMatchMujoco) {
  const std::string body = R"(
  <link name="base"><inertial><origin xyz="0.1 0 0.05" rpy="0.2 -0.3 0.4"/><mass value="2"/>
    <inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.04" iyz="0.003" izz="0.05"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0 0.2 -0.1" rpy="0.5 0.1 -0.7"/><mass value="1.5"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.015"/></inertial>
    <visual><geometry><mesh filename="package://mypkg/meshes/part.stl" scale="2 2 2"/></geometry></visual>
    <collision><geometry><mesh filename="meshes/part.stl"/></geometry></collision></link>
  <link name="tool"><inertial><origin xyz="0.05 0.02 0.3" rpy="-0.4 0.6 0.2"/><mass value="0.7"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.006"/></inertial></link>
  <link name="slider"><inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.3 0.2 0.1"/><axis xyz="1 1 0"/>
    <limit lower="-1" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="weld" type="fixed"><parent link="arm"/><child link="tool"/>
    <origin xyz="0.3 -0.1 0.2" rpy="1.0 -0.5 0.8"/></joint>
  <joint name="slide" type="prismatic"><parent link="tool"/><child link="slider"/>
    <origin xyz="0 0 0.4" rpy="0 0.3 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.2" upper="0.3" effort="1" velocity="1"/><dynamics damping="0.25"/></joint>)";
  const std::string ours = write("pkgroot/mypkg/urdf/test.urdf", "<robot name=\"t\">" + body + "</robot>");
  write("pkgroot/mypkg/meshes/part.stl", "solid x\nendsolid x\n");
  const UrdfLoadResult r = load_urdf(ours);
  const ArticulationModel& m = r.model;
  ASSERT_EQ(m.nq, 2);
  ASSERT_EQ(m.links[1].type, JointType::Slide);
  EXPECT_TRUE(m.links[1].limited);
  EXPECT_DOUBLE_EQ(m.links[1].range[0], -0.2);
  EXPECT_DOUBLE_EQ(m.links[1].range[1], 0.3);
  EXPECT_DOUBLE_EQ(m.links[1].damping, 0.25);
  EXPECT_NEAR(m.links[0].mass, 2.2, 1e-15);  // arm + tool
  ASSERT_EQ(r.geoms.size(), 2u);
  const fs::path root = fs::path(ours).parent_path().parent_path();
  EXPECT_EQ(r.geoms[0].filename, (root / "meshes/part.stl").lexically_normal().string());    // package://
  EXPECT_EQ(r.geoms[1].filename, (root / "urdf/meshes/part.stl").lexically_normal().string());  // relative
  EXPECT_DOUBLE_EQ(r.geoms[0].scale[0], 2.0);
  bool tool_site = false;
  for (const Site& s : m.sites) tool_site |= s.name == "tool" && s.body == m.body_index("arm");
  EXPECT_TRUE(tool_site);
  // MuJoCo: the same file without the meshes. MuJoCo stores a fused or rotated full inertia
  // as principal moments + axes; its axes (mjuu_eig3) are only ~4e-8 accurate here, its moments
  // and the COM to 1e-15. So: moments and COM of the merged arm+tool to 1e-12, M(q) to 1e-8
  // (measured 2e-9), the bias (velocity products, gravity) to 1e-9.
  const std::string nomesh = std::regex_replace(body, std::regex("<(visual|collision)>[^]*?</(visual|collision)>"), "");
  const std::string mjfile = write("t_mj.urdf", "<robot name=\"t\">" + nomesh + "</robot>");
  {
    Mj mj(mjfile);
    ASSERT_NE(mj.m, nullptr);
    ASSERT_EQ(mj.m->nbody, 3);
    const Link& A = m.links[0];
    const double e = principal_moments_error(A.inertia, mj.m->body_inertia + 3);
    std::printf("merged arm+tool vs MuJoCo fusestatic: mass %.3e  COM %.3e  principal moments %.3e\n",
                std::abs(A.mass - mj.m->body_mass[1]),
                rel({A.com[0], A.com[1], A.com[2]}, {mj.m->body_ipos[3], mj.m->body_ipos[4], mj.m->body_ipos[5]}), e);
    EXPECT_NEAR(A.mass, mj.m->body_mass[1], 1e-15);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(A.com[k], mj.m->body_ipos[3 + k], 1e-14);
    EXPECT_LT(e, 1e-12);
  }
  Worst w = compare(m, mjfile, 20, 5);
  EXPECT_LT(w.M, 1e-8);
  EXPECT_LT(w.h, 1e-9);
  // Floating base: the floating_base option and a <joint type="floating"> from "world" both
  // give a free root joint; MuJoCo loads the latter as a free joint too.
  const UrdfLoadResult f = load_urdf(ours, UrdfLoadOptions{true});
  ASSERT_EQ(f.model.nq, 9);
  ASSERT_EQ(f.model.nv, 8);
  EXPECT_EQ(f.model.links[0].type, JointType::Free);
  EXPECT_NEAR(f.model.links[0].mass, 2.0, 1e-15);
  const std::string fl = write("t_float.urdf", "<robot name=\"t\"><link name=\"world\"/><joint name=\"free\" type=\"floating\">"
                                               "<parent link=\"world\"/><child link=\"base\"/></joint>" + nomesh + "</robot>");
  const UrdfLoadResult f2 = load_urdf(fl);
  ASSERT_EQ(f2.model.nq, 9);
  EXPECT_EQ(f2.model.links[0].type, JointType::Free);
  for (const ArticulationModel* fm : {&f.model, &f2.model}) {
    w = compare(*fm, fl, 20, 6);
    EXPECT_LT(w.M, 1e-8);
    EXPECT_LT(w.h, 1e-8);
  }
}

TEST(RigidUrdf, ErrorsNameTheFileAndReason) {
  auto expect_error = [](const std::string& path, const std::string& what) {
    try {
      load_urdf(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const splatsim::InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  expect_error((tmpdir() / "missing.urdf").string(), "cannot open");
  expect_error(write("bad.urdf", "<robot name=\"x\"><link name=\"a\">"), "malformed XML");
  expect_error(write("norobot.urdf", "<model/>"), "no <robot>");
  expect_error(write("planar.urdf",
                     "<robot name=\"p\"><link name=\"a\"/><link name=\"b\"><inertial><mass value=\"1\"/>"
                     "<inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>"
                     "<joint name=\"j\" type=\"planar\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/></joint></robot>"),
               "planar");
  expect_error(write("loop.urdf", "<robot name=\"l\"><link name=\"a\"/><joint name=\"j\" type=\"fixed\"><parent link=\"a\"/>"
                                  "<child link=\"zz\"/></joint></robot>"),
               "invalid URDF");
}

TEST(RigidUrdf, MissingInertialInferredFromCollisionGeometryAsMujoco) {
  // A link with no <inertial>: mass, COM and inertia from its collision box and cylinder at
  // 1000 kg/m^3, as MuJoCo's URDF import infers them (inertiafromgeom).
  const std::string text = R"(<robot name="g">
  <link name="base"/>
  <link name="arm">
    <collision><origin xyz="0.1 0 -0.2" rpy="0.3 0 0"/><geometry><box size="0.1 0.2 0.3"/></geometry></collision>
    <collision><origin xyz="0 0.05 -0.4" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.2"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 1"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  const std::string file = write("inferred.urdf", text);
  const UrdfLoadResult r = load_urdf(file);
  ASSERT_EQ(r.inferred_inertia.size(), 1u);
  EXPECT_EQ(r.inferred_inertia[0], "arm");
  const Link& L = r.model.links[0];
  const double m_box = 1000 * 0.1 * 0.2 * 0.3, m_cyl = 1000 * M_PI * 0.04 * 0.04 * 0.2;
  EXPECT_NEAR(L.mass, m_box + m_cyl, 1e-12);
  EXPECT_NEAR(L.com[0], 0.1 * m_box / (m_box + m_cyl), 1e-14);
  Mj mj(file);
  ASSERT_NE(mj.m, nullptr);
  EXPECT_NEAR(L.mass, mj.m->body_mass[1], 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(L.com[k], mj.m->body_ipos[3 + k], 1e-12);
  EXPECT_LT(principal_moments_error(L.inertia, mj.m->body_inertia + 3), 1e-9);
}
