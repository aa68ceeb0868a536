// Throughput of ArticulationBatch (rigid/batch.hpp): N copies of the 7-dof KUKA iiwa
// (../shared/data/robots/pybullet_kuka_iiwa/model.urdf) with implicit-fast + PD stepped
// together, in articulation-steps/s and dof-steps/s, against looping ArticulationIntegrator
// over the same instances on the host, single-threaded. Median of --runs timed runs after one
// warm-up. Prints one CSV line per run of the program (header with --header); run it once
// per thread count as separate processes, e.g. bench/rigid_batch.sh:
//   for t in 1 2; do OMP_NUM_THREADS=$t OMP_PROC_BIND=false build/openmp/bench/bench_rigid_batch; done
// Usage: bench_rigid_batch [--instances 1024] [--steps 100] [--runs 5] [--schedule dynamic|static]
//                          [--chunk 8] [--no-host-loop] [--header]
// CSV: threads,exec_space,instances,dof,steps,schedule,chunk,batch_s,artsteps_per_s,
//      dofsteps_per_s,host_loop_s,host_loop_artsteps_per_s,speedup_vs_host_loop,flops_per_artstep,
//      gflops,max_diff_vs_host_loop,batch_min_s,artsteps_per_s_best
// (batch_s: median of the runs; batch_min_s: fastest run, the one least disturbed by other
// processes on a shared machine)
//
// Roofline note (iiwa, n = 7 links, nv = 7, implicit-fast, sparse LTDL), counted from the
// code in dynamics.hpp / integrator.hpp / ldlt.hpp (adds + multiplies, sqrt/sin/cos as 1):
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
  int instances = 1024, steps = 100, runs = 5, chunk = 8;
  bool host_loop = true, header = false;
  BatchSchedule schedule = BatchSchedule::Dynamic;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--instances" && i + 1 < argc) instances = std::atoi(argv[++i]);
    else if (a == "--steps" && i + 1 < argc) steps = std::atoi(argv[++i]);
    else if (a == "--runs" && i + 1 < argc) runs = std::atoi(argv[++i]);
    else if (a == "--chunk" && i + 1 < argc) chunk = std::atoi(argv[++i]);
    else if (a == "--schedule" && i + 1 < argc) schedule = std::strcmp(argv[++i], "dynamic") ? BatchSchedule::Static : BatchSchedule::Dynamic;
    else if (a == "--no-host-loop") host_loop = false;
    else if (a == "--header") header = true;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  const std::string shared = SPLATSIM_BENCH_SHARED_DIR;
  const ArticulationModel m = load_urdf(shared + "/data/robots/pybullet_kuka_iiwa/model.urdf").model;

  // Different states and PD targets per instance; stiff PD (implicit-fast handles it).
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1, 1), u01(0, 1);
  std::vector<Init> init(instances);
  for (Init& s : init) {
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

  ArticulationBatch<ExecSpace> batch(m, instances, Integrator::ImplicitFast);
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
  if (host_loop) {
    std::vector<ArticulationIntegrator> integ;
    integ.reserve(instances);
    for (int i = 0; i < instances; ++i) {
      integ.emplace_back(m, Integrator::ImplicitFast);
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
    for (int i = 0; i < instances; ++i) {
      std::vector<double> bq, bv;
      batch.get_state(i, bq, bv);
      for (int k = 0; k < m.nq; ++k) maxdiff = std::max(maxdiff, std::abs(bq[k] - q[i][k]));
      for (int k = 0; k < m.nv; ++k) maxdiff = std::max(maxdiff, std::abs(bv[k] - v[i][k]));
    }
  }

  const double artsteps = double(instances) * steps;
  const int threads = ExecSpace::concurrency();
  if (header)
    std::printf("threads,exec_space,instances,dof,steps,schedule,chunk,batch_s,artsteps_per_s,dofsteps_per_s,"
                "host_loop_s,host_loop_artsteps_per_s,speedup_vs_host_loop,flops_per_artstep,gflops,"
                "max_diff_vs_host_loop,batch_min_s,artsteps_per_s_best\n");
  std::printf("%d,%s,%d,%d,%d,%s,%d,%.6f,%.4e,%.4e,%.6f,%.4e,%.3f,%.0f,%.3f,%.3e,%.6f,%.4e\n", threads, ExecSpace::name(),
              instances, m.nv, steps, schedule == BatchSchedule::Static ? "static" : "dynamic", chunk, tb,
              artsteps / tb, artsteps * m.nv / tb, th, host_loop ? artsteps / th : 0.0, host_loop ? th / tb : 0.0,
              kFlopsPerArtStep, kFlopsPerArtStep * artsteps / tb * 1e-9, maxdiff, tmin, artsteps / tmin);
  return 0;
}
