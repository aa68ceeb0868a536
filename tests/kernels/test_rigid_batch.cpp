// ArticulationBatch (rigid/batch.hpp): many articulations stepped by one Kokkos kernel give the
// same trajectories as ArticulationIntegrator stepping each alone (bit for bit on host
// backends), for every integrator, for N copies of the iiwa and for a batch mixing the iiwa
// with the URDF and MJCF acrobots; a failing instance (NaN input, non-positive-definite
// implicit matrix) is reported by index and frozen while the others go on untouched; an
// external force on one instance moves that instance only.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "common/errors.hpp"
#include "rigid/batch.hpp"
#include "rigid/mjcf_loader.hpp"
#include "rigid/urdf_loader.hpp"
#include "support/rigid_batch_support.hpp"

using namespace splatsim;
using namespace splatsim::rigid;
using splatsim::test::TestExecSpace;
using Batch = ArticulationBatch<TestExecSpace>;

namespace {

using test::iiwa;
using test::kRobots;
constexpr double kTol = test::kBatchTol;

const ArticulationModel& acrobot_urdf() {
  static const ArticulationModel m = load_urdf(kRobots + "drake_acrobot_urdf/Acrobot.urdf").model;
  return m;
}
const ArticulationModel& acrobot_mjcf() {
  static const ArticulationModel m = load_mjcf(kRobots + "dm_control_acrobot/acrobot.xml").model;
  return m;
}

struct Gains {
  double kp_lo, kp_hi, kd_lo, kd_hi;
};

// One instance's initial state and inputs.
struct Case {
  std::vector<double> q, v, tau, springref, fext;
  std::vector<PdController> pd;
};

Case random_case(const ArticulationModel& m, std::mt19937_64& rng, const Gains& g) {
  std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
  Case c;
  c.q = m.qpos0;
  for (const Link& L : m.links)
    if (L.type == JointType::Hinge) c.q[L.qadr] = u(rng);
  c.v.resize(m.nv);
  c.tau.resize(m.nv);
  c.springref.resize(m.nv);
  c.pd.resize(m.nv);
  for (int d = 0; d < m.nv; ++d) {
    c.v[d] = u(rng);
    c.tau[d] = 0.5 * u(rng);
    c.springref[d] = 0.3 * u(rng);
    c.pd[d].q_target = u(rng);
    c.pd[d].qd_target = 0.2 * u(rng);
    c.pd[d].kp = g.kp_lo + (g.kp_hi - g.kp_lo) * u01(rng);
    c.pd[d].kd = g.kd_lo + (g.kd_hi - g.kd_lo) * u01(rng);
  }
  c.fext.assign(6 * m.nlinks(), 0.0);
  return c;
}

struct Settings {
  const char* name;
  Integrator integrator;
  bool euler_implicit_damping, dense;
  Gains gains;
};

void apply(Batch& b, int i, const Case& c) {
  b.set_state(i, c.q, c.v);
  b.set_tau(i, c.tau);
  b.set_springref(i, c.springref);
  b.set_pd(i, c.pd);
  b.set_fext(i, c.fext);
}

// The single-articulation reference: `steps` steps of ArticulationIntegrator.
void reference(const ArticulationModel& m, const Settings& s, double dt, const Case& c, int steps,
               std::vector<double>& q, std::vector<double>& v) {
  ArticulationIntegrator integ(m, s.integrator);
  integ.dt = dt;
  integ.euler_implicit_damping = s.euler_implicit_damping;
  integ.dense = s.dense;
  integ.tau = c.tau;
  integ.springref = c.springref;
  integ.pd = c.pd;
  integ.fext = c.fext;
  q = c.q;
  v = c.v;
  for (int k = 0; k < steps; ++k) ASSERT_TRUE(integ.step(q, v)) << "reference failed at step " << k;
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double e = 0;
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k) e = std::max(e, std::abs(a[k] - b[k]));
  return e;
}

const Settings kSettings[] = {
    {"ExplicitEuler", Integrator::ExplicitEuler, false, false, {5, 30, 0.05, 0.3}},
    {"SemiImplicitEuler", Integrator::SemiImplicitEuler, false, false, {5, 30, 0.05, 0.3}},
    {"SemiImplicitEulerImplicitDamping", Integrator::SemiImplicitEuler, true, false, {5, 30, 0.05, 0.3}},
    {"ImplicitFast", Integrator::ImplicitFast, false, false, {100, 2000, 5, 50}},  // stiff PD
    {"ImplicitFastDense", Integrator::ImplicitFast, false, true, {100, 2000, 5, 50}},
    {"RK4", Integrator::RK4, false, false, {5, 30, 0.05, 0.3}},
};

class RigidBatchIntegrators : public ::testing::TestWithParam<int> {};

}  // namespace

// 64 iiwa copies, each with its own state, PD targets/gains, torques and spring references,
// stepped 500 times in three calls (1 + 199 + 300) vs ArticulationIntegrator per instance.
TEST_P(RigidBatchIntegrators, IiwaCopiesMatchSingleIntegrator) {
  const Settings& s = kSettings[GetParam()];
  SCOPED_TRACE(s.name);
  const ArticulationModel& m = iiwa();
  ASSERT_EQ(m.nv, 7);
  const int N = 64, steps = 500;
  Batch b(m, N, s.integrator);
  EXPECT_EQ(b.size(), N);
  EXPECT_DOUBLE_EQ(b.dt, m.timestep);
  b.euler_implicit_damping = s.euler_implicit_damping;
  b.dense = s.dense;
  if (GetParam() % 2 == 1) {  // exercise the static schedule and an odd chunk too
    b.schedule = BatchSchedule::Static;
    b.chunk_size = GetParam() == 1 ? 3 : 0;
  }
  std::mt19937_64 rng(1234 + GetParam());
  std::vector<Case> cases;
  for (int i = 0; i < N; ++i) {
    cases.push_back(random_case(m, rng, s.gains));
    apply(b, i, cases.back());
  }
  for (int n : {1, 199, 300}) {
    const BatchStepResult r = b.step(n);
    ASSERT_TRUE(r.ok()) << batch_failure_message(r, b.layout());
  }
  EXPECT_EQ(b.steps_done(), steps);
  double worst = 0, moved = 0, spread = 0;
  std::vector<double> q0, v0;
  for (int i = 0; i < N; ++i) {
    std::vector<double> q, v, qr, vr;
    b.get_state(i, q, v);
    reference(m, s, b.dt, cases[i], steps, qr, vr);
    worst = std::max({worst, max_abs_diff(q, qr), max_abs_diff(v, vr)});
    moved = std::max(moved, max_abs_diff(q, cases[i].q));
    if (i == 0) { q0 = q; v0 = v; }
    else spread = std::max(spread, max_abs_diff(q, q0));
    EXPECT_EQ(b.status(i), BatchStatus::Ok);
  }
  EXPECT_LE(worst, kTol);
  EXPECT_GT(moved, 0.1);   // the trajectories went somewhere
  EXPECT_GT(spread, 0.1);  // and each instance its own way
}

INSTANTIATE_TEST_SUITE_P(All, RigidBatchIntegrators, ::testing::Range(0, 6),
                         [](const ::testing::TestParamInfo<int>& p) { return std::string(kSettings[p.param].name); });

// iiwa (URDF, 7 dof, 7 links), Drake's acrobot (URDF) and dm_control's acrobot (MJCF, its own
// gravity and damping) in one batch: concatenated links, per-instance offsets.
TEST(RigidBatch, MixedModelsMatchSingleIntegrator) {
  const std::vector<const ArticulationModel*> models = {&iiwa(), &acrobot_urdf(), &acrobot_mjcf()};
  const std::vector<int> counts = {5, 7, 3};
  ASSERT_EQ(acrobot_urdf().nv, 2);
  ASSERT_EQ(acrobot_mjcf().nv, 2);
  for (int si : {3, 5, 1}) {  // ImplicitFast, RK4, SemiImplicitEuler
    const Settings& s = kSettings[si];
    SCOPED_TRACE(s.name);
    Batch b(models, counts, s.integrator);
    ASSERT_EQ(b.size(), 15);
    EXPECT_EQ(b.nmodels(), 3);
    EXPECT_EQ(b.first_instance(1), 5);
    EXPECT_EQ(b.first_instance(2), 12);
    EXPECT_EQ(b.model_of(4), 0);
    EXPECT_EQ(b.model_of(5), 1);
    EXPECT_EQ(b.model_of(14), 2);
    EXPECT_EQ(b.instance(14).nv, 2);
    EXPECT_EQ(b.instance(14).link_off, b.instance(12).link_off);  // copies share their links
    b.dt = 0.0025;  // per batch, not the first model's 0.002
    std::mt19937_64 rng(77 + si);
    std::vector<Case> cases;
    for (int i = 0; i < b.size(); ++i) {
      cases.push_back(random_case(*models[b.model_of(i)], rng, s.gains));
      apply(b, i, cases.back());
    }
    // the initial state round-trips
    EXPECT_EQ(b.qpos(13), cases[13].q);
    EXPECT_EQ(b.qvel(6), cases[6].v);
    const BatchStepResult r = b.step(500);
    ASSERT_TRUE(r.ok()) << batch_failure_message(r, b.layout());
    double worst = 0;
    for (int i = 0; i < b.size(); ++i) {
      std::vector<double> q, v, qr, vr;
      b.get_state(i, q, v);
      ASSERT_EQ(q.size(), models[b.model_of(i)]->qpos0.size());
      reference(*models[b.model_of(i)], s, b.dt, cases[i], 500, qr, vr);
      worst = std::max({worst, max_abs_diff(q, qr), max_abs_diff(v, vr)});
      EXPECT_GT(max_abs_diff(q, cases[i].q), 0.01) << "instance " << i;
    }
    EXPECT_LE(worst, kTol);
  }
}

// A NaN torque on instance 11 gives a non-finite state, a hugely negative kd on instance 4
// makes M + dt kd indefinite (implicit-fast): both are reported by index at step 0, frozen at
// their initial state, and every other instance still matches its reference exactly.
TEST(RigidBatch, FailuresReportedByIndexOthersUnaffected) {
  const ArticulationModel& m = iiwa();
  const Settings& s = kSettings[3];
  const int N = 16, steps = 50;
  Batch b(m, N, s.integrator);
  std::mt19937_64 rng(5);
  std::vector<Case> cases;
  for (int i = 0; i < N; ++i) {
    cases.push_back(random_case(m, rng, s.gains));
    apply(b, i, cases.back());
  }
  std::vector<double> bad_tau = cases[11].tau;
  bad_tau[3] = std::nan("");
  b.set_tau(11, bad_tau);
  std::vector<PdController> bad_pd = cases[4].pd;
  bad_pd[5].kd = -1e6;
  b.set_pd(4, bad_pd);

  BatchStepResult r = b.step(steps);
  EXPECT_EQ(r.failed, 2);
  EXPECT_EQ(r.first_failed, 4);
  EXPECT_EQ(r.first_status, BatchStatus::NotPositiveDefinite);
  EXPECT_EQ(r.first_step, 0);
  EXPECT_EQ(b.failed_instances(), (std::vector<int>{4, 11}));
  EXPECT_EQ(b.status(11), BatchStatus::NonFinite);
  EXPECT_EQ(b.failed_at_step(11), 0);
  EXPECT_EQ(b.failed_at_step(3), -1);
  const std::string msg = batch_failure_message(r, b.layout());
  EXPECT_NE(msg.find("instance 4"), std::string::npos) << msg;
  EXPECT_THROW(check_batch_result(r, b.layout()), NumericalError);
  // frozen at the state before the failing step
  EXPECT_EQ(b.qpos(11), cases[11].q);
  EXPECT_EQ(b.qvel(11), cases[11].v);
  EXPECT_EQ(b.qpos(4), cases[4].q);
  for (int i = 0; i < N; ++i) {
    if (i == 4 || i == 11) continue;
    std::vector<double> q, v, qr, vr;
    b.get_state(i, q, v);
    reference(m, s, b.dt, cases[i], steps, qr, vr);
    EXPECT_LE(std::max(max_abs_diff(q, qr), max_abs_diff(v, vr)), kTol) << "instance " << i;
  }
  // Stepping on: the frozen ones are still counted and stay put.
  r = b.step(10);
  EXPECT_EQ(r.failed, 2);
  EXPECT_EQ(r.first_step, 0);
  EXPECT_EQ(b.qpos(11), cases[11].q);
  // A later failure is dated by the batch's step counter (60 steps done): instance 7.
  std::vector<double> nan_ref = cases[7].springref;
  nan_ref[0] = std::nan("");
  b.set_springref(7, nan_ref);
  const std::vector<double> q7 = b.qpos(7);
  r = b.step(5);
  EXPECT_EQ(r.failed, 3);
  EXPECT_EQ(b.status(7), BatchStatus::NonFinite);
  EXPECT_EQ(b.failed_at_step(7), 60);
  EXPECT_EQ(b.qpos(7), q7);
  // Repaired inputs and a fresh state clear an instance; it then matches its reference.
  b.set_tau(11, cases[11].tau);
  b.set_state(11, cases[11].q, cases[11].v);
  EXPECT_EQ(b.status(11), BatchStatus::Ok);
  r = b.step(steps);
  EXPECT_EQ(r.failed, 2);
  std::vector<double> qr, vr;
  reference(m, s, b.dt, cases[11], steps, qr, vr);
  EXPECT_LE(max_abs_diff(b.qpos(11), qr), kTol);
  EXPECT_LE(max_abs_diff(b.qvel(11), vr), kTol);
}

// Eight identical iiwa copies; a 10 N force along the link x axis at the last link of
// instance 5 only: the seven others stay identical to the unforced reference and instance 5
// matches ArticulationIntegrator with the same fext (link frame, [torque; force]).
// nvcc: an extended __host__ __device__ lambda may not sit in a gtest TestBody (private), so
// the device loops of these tests live in free functions.
namespace {
// The couplers' path: a wrench written into the batch's device View by a kernel.
template <class V>
void write_wrench_on_device(const V& fext, int off) {
  Kokkos::parallel_for(
      Kokkos::RangePolicy<TestExecSpace>(0, 6), KOKKOS_LAMBDA(const int k) {
        const double w[6] = {0, 0, 0.2, 10, 0, 0};
        fext(off + k) = w[k];
      });
}
}  // namespace

TEST(RigidBatch, ExternalForceMovesOnlyItsInstance) {
  const ArticulationModel& m = iiwa();
  const Settings& s = kSettings[3];
  const int N = 8, steps = 200;
  Batch b(m, N, s.integrator);
  std::mt19937_64 rng(11);
  const Case c = random_case(m, rng, s.gains);
  for (int i = 0; i < N; ++i) apply(b, i, c);
  const int last = m.nlinks() - 1;
  const double wrench[6] = {0, 0, 0.2, 10, 0, 0};
  b.set_link_force(5, last, wrench);
  ASSERT_TRUE(b.step(steps).ok());
  std::vector<double> qr, vr, qf, vf;
  reference(m, s, b.dt, c, steps, qr, vr);
  Case cf = c;
  for (int k = 0; k < 6; ++k) cf.fext[6 * last + k] = wrench[k];
  reference(m, s, b.dt, cf, steps, qf, vf);
  EXPECT_GT(max_abs_diff(qf, qr), 1e-3);  // the force matters
  for (int i = 0; i < N; ++i) {
    std::vector<double> q, v;
    b.get_state(i, q, v);
    if (i == 5) {
      EXPECT_LE(std::max(max_abs_diff(q, qf), max_abs_diff(v, vf)), kTol);
    } else {
      EXPECT_LE(std::max(max_abs_diff(q, qr), max_abs_diff(v, vr)), kTol) << "instance " << i;
    }
  }
  // The same force written through the device View (the couplers' path) on instance 2.
  {
    auto fext = b.device_fext();
    const int off = b.instance(2).fext_off + 6 * last;
    write_wrench_on_device(fext, off);
    b.device_modified(Batch::Array::Fext);
  }
  b.set_state(2, c.q, c.v);
  b.set_state(5, c.q, c.v);
  ASSERT_TRUE(b.step(steps).ok());
  EXPECT_LE(max_abs_diff(b.qpos(2), qf), kTol);
  EXPECT_LE(max_abs_diff(b.qpos(5), qf), kTol);
  EXPECT_GT(max_abs_diff(b.qpos(1), qf), 1e-3);
}

TEST(RigidBatch, RejectsBadArguments) {
  const ArticulationModel& m = iiwa();
  Batch b(m, 3);
  EXPECT_THROW(b.set_state(3, m.qpos0, std::vector<double>(7, 0.0)), InputError);
  EXPECT_THROW(b.set_state(-1, m.qpos0, std::vector<double>(7, 0.0)), InputError);
  EXPECT_THROW(b.set_state(0, m.qpos0, std::vector<double>(6, 0.0)), InputError);
  EXPECT_THROW(b.set_fext(0, std::vector<double>(7, 0.0)), InputError);
  EXPECT_THROW(Batch({&m, &m}, {1}), InputError);
  EXPECT_THROW(Batch({&m}, {-1}), InputError);
  ArticulationModel broken = m;
  broken.links[2].dadr = 0;
  EXPECT_THROW(Batch(broken, 1), InputError);
  // Defaults: qpos0, zero velocity; an empty batch steps.
  EXPECT_EQ(b.qpos(2), m.qpos0);
  EXPECT_EQ(b.qvel(2), std::vector<double>(7, 0.0));
  Batch empty(m, 0);
  EXPECT_TRUE(empty.step(3).ok());
}
