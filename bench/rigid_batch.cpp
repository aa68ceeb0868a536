// Throughput of ArticulationBatch (rigid/batch.hpp): N copies of the 7-dof KUKA iiwa
// (../shared/data/robots/pybullet_kuka_iiwa/model.urdf) with implicit-fast + PD stepped
// together, in articulation-steps/s and dof-steps/s, against looping ArticulationIntegrator
// over the same instances on the host, single-threaded. Median of --runs timed runs after one
// warm-up. Prints one CSV line per run of the program (header with --header); run it once
// per thread count as separate processes, e.g. bench/rigid_batch.sh:
//   for t in 1 2; do OMP_NUM_THREADS=$t OMP_PROC_BIND=false build/openmp/bench/bench_rigid_batch; done
// Usage: bench_rigid_batch [--instances 1024] [--steps 100] [--runs 5] [--schedule dynamic|static]
//                          [--chunk 8] [--no-host-loop] [--header]
//                          [--model iiwa|box|humanoid] [--max-contacts 16] [--semi-implicit]
// --model box / humanoid: the ground-contact case (ArticulationBatch::enable_ground_contacts):
// free boxes (0.2 x 0.15 x 0.1 m) dropped from 0.05-0.5 m with random tilts, or MuJoCo's
// humanoid (../shared/data/robots/mujoco_humanoid/humanoid.xml, capsules and spheres, 27 dofs)
// dropped from its standing pose, raised 0-0.3 m and turned at random; implicit-fast, no PD;
// the host loop is then ContactStepper (ground only: self collision and joint limits off, as
// in the kernel). Default --steps for them: 500 (1 s box, 2.5 s humanoid: falling, landing and
// resting all timed).
// CSV: threads,exec_space,instances,dof,steps,schedule,chunk,batch_s,artsteps_per_s,
//      dofsteps_per_s,host_loop_s,host_loop_artsteps_per_s,speedup_vs_host_loop,flops_per_artstep,
//      gflops,max_diff_vs_host_loop,batch_min_s,artsteps_per_s_best,model,max_contacts,
//      contacts_at_end,dropped_contacts (dropped: since enabling, warm-up and all runs)
// (flops_per_artstep / gflops: the iiwa estimate below; 0 for the contact models)
// (batch_s: median of the runs; batch_min_s: fastest run, the one least disturbed by other
// processes on a shared machine)
//
// Roofline note (iiwa, n = 7 links, nv = 7, implicit-fast, sparse LTDL), counted from the
// code in kernels/rigid/dynamics.hpp / step.hpp / ldlt.hpp (adds + multiplies, sqrt/sin/cos as 1):
//   forward kinematics  ~ 7 x 215  (quat_to_mat x2, 3x3 products, axis-angle)      ~ 1.5 k
//   RNEA                ~ 7 x 330  (2 motion transforms, inertia products, cross)   ~ 2.3 k
//   CRBA                ~ 7 x 270 (6x6 inertias) + 6 x 6 x 160 (composites) +
//                          28 x 60 (force propagation for M's columns)              ~ 9.3 k
//   PD/passive + LTDL factor (chain: nv^3/3) + solve (2 nv^2) + integrate          ~ 0.4 k
//   total ~ 13.5 k flop per articulation-step (kFlopsPerArtStep below). Cross-check with
//   valgrind --tool=lackey --detailed-counts=yes (4 instances x 2 x 50 steps minus a 0-step run):
//   15.2 k 128-bit-lane FP IR ops per articulation-step (an upper bound: lane moves included),
//   8.4 k 8-byte loads and 2.5 k stores (~88 kB of L1 traffic) per articulation-step.
// Bytes: one kernel launch runs all --steps steps of an instance in one thread; its working set
// (LinkStates 7 x 528 B, work 476 + 14 doubles = 3.9 kB, state 128 B, shared links 7 x 296 B)
// is ~10 kB and stays in L1/L2, so DRAM traffic is ~ 0.2 kB per instance per launch (state and
// inputs in and out), i.e. ~2 B per articulation-step at 100 steps per launch: the arithmetic
// intensity against DRAM is ~ 7000 flop/B, far right of any ridge point (~10 flop/B): the
// kernel is bound by the core's scalar, dependent floating-point work (latency of short
// dependency chains, no SIMD across instances), not by memory. L1 traffic is ~ 1 load or store
// per 1-2 flops (~90 kB per articulation-step, lackey). At ~5e5 articulation-steps/s per core
// that is ~6.7 GFLOP/s, about half of a Zen core's scalar (non-SIMD) peak.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "rigid/batch.hpp"
#include "rigid/contacts.hpp"
#include "rigid/mjcf_loader.hpp"
#include "rigid/urdf_loader.hpp"

using namespace splatsim;
using namespace splatsim::rigid;

namespace {
constexpr double kFlopsPerArtStep = 13.5e3;  // estimate, see the header comment

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Init {
  std::vector<double> q, v;
  std::vector<PdController> pd;
};
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  int instances = 1024, steps = -1, runs = 5, chunk = 8, max_contacts = 16;
  bool host_loop = true, header = false;
  std::string model = "iiwa";
  Integrator integrator = Integrator::ImplicitFast;
  BatchSchedule schedule = BatchSchedule::Dynamic;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--instances" && i + 1 < argc) instances = std::atoi(argv[++i]);
    else if (a == "--steps" && i + 1 < argc) steps = std::atoi(argv[++i]);
    else if (a == "--runs" && i + 1 < argc) runs = std::atoi(argv[++i]);
    else if (a == "--chunk" && i + 1 < argc) chunk = std::atoi(argv[++i]);
    else if (a == "--schedule" && i + 1 < argc) schedule = std::strcmp(argv[++i], "dynamic") ? BatchSchedule::Static : BatchSchedule::Dynamic;
    else if (a == "--no-host-loop") host_loop = false;
    else if (a == "--model" && i + 1 < argc) model = argv[++i];
    else if (a == "--max-contacts" && i + 1 < argc) max_contacts = std::atoi(argv[++i]);
    else if (a == "--semi-implicit") integrator = Integrator::SemiImplicitEuler;  // batch and host loop
    else if (a == "--header") header = true;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  const std::string shared = SPLATSIM_BENCH_SHARED_DIR;
  const bool contacts = model != "iiwa";
  if (model != "iiwa" && model != "box" && model != "humanoid") {
    std::fprintf(stderr, "unknown model %s (iiwa, box, humanoid)\n", model.c_str());
    return 2;
  }
  if (steps < 0) steps = contacts ? 500 : 100;
  ArticulationModel m;
  if (model == "iiwa") {
    m = load_urdf(shared + "/data/robots/pybullet_kuka_iiwa/model.urdf").model;
  } else if (model == "humanoid") {
    m = load_mjcf(shared + "/data/robots/mujoco_humanoid/humanoid.xml").model;
  } else {
    const V3 half{{0.2, 0.15, 0.1}};
    m.name = "box";
    Link L = free_box_link(2.0, half);
    L.body = 1;
    m.links = {L};
    m.link_names = {"box"};
    m.body_names = {"world", "box"};
    m.body_link = {-1, 0};
    m.finalize_addresses();
    CollisionShape sh;
    sh.type = ShapeType::Box;
    sh.link = 0;
    sh.size = half;
    m.shapes = {sh};
    m.timestep = 0.002;
  }
  ContactParams cparams;  // the host loop's (contact models): ground only, as the kernel
  cparams.self_collision = false;
  cparams.limits = false;
  BatchContactParams bparams = batch_contact_params(cparams);
  bparams.max_contacts = max_contacts;

  // Different states and PD targets per instance; stiff PD (implicit-fast handles it).
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
  std::vector<Init> init(instances);
  auto random_quat = [&](double* q) {
    std::normal_distribution<double> n(0, 1);
    double s = 0;
    for (int k = 0; k < 4; ++k) { q[k] = n(rng); s += q[k] * q[k]; }
    for (int k = 0; k < 4; ++k) q[k] /= std::sqrt(s);
  };
  for (Init& s : init) {
    if (contacts) {
      s.q = m.qpos0;
      s.v.assign(m.nv, 0.0);
      s.pd.assign(m.nv, PdController{});
      if (model == "box") {
        random_quat(&s.q[3]);
        s.q[2] = 0.05 + 0.45 * u01(rng) + 0.27;  // lowest corner 0.05-0.5 m up (bound 0.27 m)
      } else {  // humanoid: standing pose raised 0-0.3 m, turned about z, tilted up to 0.3 rad
        const double yaw = 3.14159 * u(rng), tilt = 0.3 * u(rng);
        const double qz[4] = {std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)}, qx[4] = {std::cos(tilt / 2), std::sin(tilt / 2), 0, 0};
        quat_mul(qz, qx, &s.q[3]);
        s.q[2] += 0.3 * u01(rng);
        for (int k = 7; k < m.nq; ++k) s.q[k] += 0.1 * u(rng);
      }
      continue;
    }
    s.q = m.qpos0;
    for (double& x : s.q) x = u(rng);
    s.v.resize(m.nv);
    s.pd.resize(m.nv);
    for (int d = 0; d < m.nv; ++d) {
      s.v[d] = u(rng);
      s.pd[d].q_target = 0.5 * u(rng);
      s.pd[d].kp = 100 + 900 * u01(rng);
      s.pd[d].kd = 5 + 20 * u01(rng);
    }
  }

  ArticulationBatch<ExecSpace> batch(m, instances, integrator);
  if (contacts) batch.enable_ground_contacts(bparams);
  batch.schedule = schedule;
  batch.chunk_size = chunk;
  for (int i = 0; i < instances; ++i) batch.set_pd(i, init[i].pd);
  auto reset = [&] {
    for (int i = 0; i < instances; ++i) batch.set_state(i, init[i].q, init[i].v);
  };
  reset();
  if (!batch.step(steps).ok()) { std::fprintf(stderr, "warm-up failed\n"); return 3; }  // warm-up
  std::vector<double> times;
  for (int r = 0; r < runs; ++r) {
    reset();
    batch.step(0);  // copies the new states to the device outside the timed region
    Kokkos::fence();
    const double t0 = now();
    const BatchStepResult res = batch.step(steps);
    Kokkos::fence();
    times.push_back(now() - t0);
    if (!res.ok()) { std::fprintf(stderr, "%s\n", batch_failure_message(res, batch.layout()).c_str()); return 3; }
  }
  const double tb = median(times), tmin = *std::min_element(times.begin(), times.end());

  // The host loop: ArticulationIntegrator on each instance in turn, one thread.
  double th = 0, maxdiff = 0;
  // Largest difference of the batch's states from the host loop's.
  const auto diff_from = [&](const std::vector<std::vector<double>>& q, const std::vector<std::vector<double>>& v) {
    double d = 0;
    for (int i = 0; i < instances; ++i) {
      std::vector<double> bq, bv;
      batch.get_state(i, bq, bv);
      for (int k = 0; k < m.nq; ++k) d = std::max(d, std::abs(bq[k] - q[i][k]));
      for (int k = 0; k < m.nv; ++k) d = std::max(d, std::abs(bv[k] - v[i][k]));
    }
    return d;
  };
  if (host_loop && contacts) {
    std::vector<ContactStepper> cs;
    std::vector<double> ht;
    std::vector<std::vector<double>> q(instances), v(instances);
    for (int r = 0; r < std::max(1, runs / 2); ++r) {
      cs.clear();
      cs.reserve(instances);
      for (int i = 0; i < instances; ++i) {
        cs.emplace_back(m, cparams);
        cs.back().integrator = integrator;
        q[i] = init[i].q;
        v[i] = init[i].v;
      }
      const double t0 = now();
      for (int i = 0; i < instances; ++i)
        for (int s = 0; s < steps; ++s) cs[i].step(q[i], v[i]);
      ht.push_back(now() - t0);
    }
    th = median(ht);
    maxdiff = diff_from(q, v);
  } else if (host_loop) {
    std::vector<ArticulationIntegrator> integ;
    integ.reserve(instances);
    for (int i = 0; i < instances; ++i) {
      integ.emplace_back(m, integrator);
      integ.back().pd = init[i].pd;
    }
    std::vector<double> ht;
    std::vector<std::vector<double>> q(instances), v(instances);
    for (int r = 0; r < std::max(1, runs / 2); ++r) {
      for (int i = 0; i < instances; ++i) { q[i] = init[i].q; v[i] = init[i].v; }
      const double t0 = now();
      for (int i = 0; i < instances; ++i)
        for (int s = 0; s < steps; ++s) integ[i].step(q[i], v[i]);
      ht.push_back(now() - t0);
    }
    th = median(ht);
    maxdiff = diff_from(q, v);
  }

  const double artsteps = double(instances) * steps;
  const double flops = contacts ? 0.0 : kFlopsPerArtStep;
  long nc_end = 0;
  for (int i = 0; contacts && i < instances; ++i) nc_end += batch.ground_contacts(i);
  const int threads = ExecSpace::concurrency();
  if (header)
    std::printf("threads,exec_space,instances,dof,steps,schedule,chunk,batch_s,artsteps_per_s,dofsteps_per_s,"
                "host_loop_s,host_loop_artsteps_per_s,speedup_vs_host_loop,flops_per_artstep,gflops,"
                "max_diff_vs_host_loop,batch_min_s,artsteps_per_s_best,model,max_contacts,contacts_at_end,"
                "dropped_contacts\n");
  std::printf("%d,%s,%d,%d,%d,%s,%d,%.6f,%.4e,%.4e,%.6f,%.4e,%.3f,%.0f,%.3f,%.3e,%.6f,%.4e,%s,%d,%ld,%ld\n", threads,
              ExecSpace::name(), instances, m.nv, steps, schedule == BatchSchedule::Static ? "static" : "dynamic", chunk,
              tb, artsteps / tb, artsteps * m.nv / tb, th, host_loop ? artsteps / th : 0.0, host_loop ? th / tb : 0.0,
              flops, flops * artsteps / tb * 1e-9, maxdiff, tmin, artsteps / tmin, model.c_str(),
              contacts ? max_contacts : 0, nc_end, contacts ? batch.ground_contacts_dropped_total() : 0L);
  return 0;
}
