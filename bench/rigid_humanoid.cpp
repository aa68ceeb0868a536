// Humanoid with contacts: steps per second of our ContactStepper against MuJoCo 2.2.2 mj_step on
// the same file (../shared/data/robots/mujoco_humanoid/humanoid.xml), same timestep (5 ms),
// same initial state (qpos0: standing, then falling onto the floor), ground and self collision
// per the file's filters. Each run simulates `--steps` steps from qpos0; the best of `--runs`
// interleaved runs is reported. Our stepper: SemiImplicitEuler with implicit joint damping (what MuJoCo's
// default Euler integrator does) and ImplicitFast. With --profile, the time per phase.
// Usage: bench_rigid_humanoid [--steps 2000] [--runs 5] [--iterations 50] [--vtol 1e-6] [--profile] [--csv FILE (append)]
// (--iterations / --vtol: ContactParams::iterations / velocity_tolerance)
#include <mujoco/mujoco.h>

#include <Kokkos_Core.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "bench_csv.hpp"
#include "rigid/contacts.hpp"
#include "rigid/mjcf_loader.hpp"

using namespace splatsim::rigid;
namespace bench = splatsim::bench;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Result {
  double steps_per_s = 0, contacts = 0, min_z = 0, sweeps = 0;
};

Result run_ours(const ArticulationModel& m, Integrator integ, int steps, int runs, int iterations, double vtol,
                bool profile) {
  Result best;
  for (int r = 0; r < runs; ++r) {
    ContactParams p;
    p.iterations = iterations;
    if (vtol >= 0) p.velocity_tolerance = vtol;
    ContactStepper s(m, p);
    s.integrator = integ;
    s.euler_implicit_damping = integ == Integrator::SemiImplicitEuler;
    s.profile = profile && r == runs - 1;
    std::vector<double> q = m.qpos0, v(m.nv, 0.0);
    long nc = 0, sw = 0;
    const double t0 = now();
    for (int k = 0; k < steps; ++k) {
      if (!s.step(q, v)) { std::fprintf(stderr, "step failed\n"); std::exit(1); }
      nc += static_cast<long>(s.contacts().size());
      sw += s.last_iterations();
    }
    const double sps = steps / (now() - t0);
    if (sps > best.steps_per_s) best = Result{sps, double(nc) / steps, q[2], double(sw) / steps};
    if (s.profile) {
      const StepTiming& t = s.timing();
      const double us = 1e6 / t.steps;
      std::printf("  profile (us/step): dynamics %.2f  collision %.2f  rows %.2f  solve %.2f  integrate %.2f\n",
                  t.dynamics * us, t.collision * us, t.rows * us, t.solve * us, t.integrate * us);
    }
  }
  return best;
}

Result run_mujoco(const std::string& path, int steps, int runs) {
  char err[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof(err));
  if (!m) { std::fprintf(stderr, "MuJoCo: %s\n", err); std::exit(1); }
  mjData* d = mj_makeData(m);
  Result best;
  for (int r = 0; r < runs; ++r) {
    mj_resetData(m, d);
    long nc = 0;
    const double t0 = now();
    for (int k = 0; k < steps; ++k) {
      mj_step(m, d);
      nc += d->ncon;
    }
    const double sps = steps / (now() - t0);
    if (sps > best.steps_per_s) best = Result{sps, double(nc) / steps, d->qpos[2], 0};
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  return best;
}

// `copies` humanoids stepped concurrently, one per host thread (Kokkos' host space), each with
// its own stepper or mjData: total steps per second on all the threads.
double parallel_ours(const ArticulationModel& m, int copies, int steps, int iterations) {
  std::vector<std::unique_ptr<ContactStepper>> st;
  std::vector<std::vector<double>> q(copies, m.qpos0), v(copies, std::vector<double>(m.nv, 0.0));
  for (int c = 0; c < copies; ++c) {
    ContactParams p;
    p.iterations = iterations;
    st.push_back(std::make_unique<ContactStepper>(m, p));
    st.back()->integrator = Integrator::ImplicitFast;
  }
  const double t0 = now();
  Kokkos::parallel_for(Kokkos::RangePolicy<Kokkos::DefaultHostExecutionSpace, Kokkos::Schedule<Kokkos::Static>>(0, copies),
                       [&](int c) {
                         for (int k = 0; k < steps; ++k) st[c]->step(q[c], v[c]);
                       });
  Kokkos::fence();
  return double(copies) * steps / (now() - t0);
}

double parallel_mujoco(const std::string& path, int copies, int steps) {
  char err[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof(err));
  if (!m) { std::fprintf(stderr, "MuJoCo: %s\n", err); std::exit(1); }
  std::vector<mjData*> d(copies);
  for (auto& x : d) x = mj_makeData(m);
  const double t0 = now();
  Kokkos::parallel_for(Kokkos::RangePolicy<Kokkos::DefaultHostExecutionSpace, Kokkos::Schedule<Kokkos::Static>>(0, copies),
                       [&](int c) {
                         for (int k = 0; k < steps; ++k) mj_step(m, d[c]);
                       });
  Kokkos::fence();
  const double sps = double(copies) * steps / (now() - t0);
  for (auto& x : d) mj_deleteData(x);
  mj_deleteModel(m);
  return sps;
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  int steps = 2000, runs = 5, iterations = 50;
  double vtol = -1;
  bool profile = false;
  std::string csv_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--steps" && i + 1 < argc) steps = std::atoi(argv[++i]);
    else if (a == "--runs" && i + 1 < argc) runs = std::atoi(argv[++i]);
    else if (a == "--iterations" && i + 1 < argc) iterations = std::atoi(argv[++i]);
    else if (a == "--vtol" && i + 1 < argc) vtol = std::atof(argv[++i]);
    else if (a == "--profile") profile = true;
    else if (a == "--csv" && i + 1 < argc) csv_path = argv[++i];
    else { std::fprintf(stderr, "usage: %s [--steps N] [--runs N] [--iterations N] [--vtol V] [--profile] [--csv FILE]\n", argv[0]); return 2; }
  }
  const std::string path = std::string(SPLATSIM_BENCH_SHARED_DIR) + "/data/robots/mujoco_humanoid/humanoid.xml";
  const ArticulationModel m = load_mjcf(path).model;
  std::printf("humanoid.xml: nv %d, %zu shapes, dt %.3g s, %d steps from qpos0 (falling), best of %d runs, PGS %d sweeps\n",
              m.nv, m.shapes.size(), m.timestep, steps, runs, iterations);
  // Interleaved runs, so that a change of machine load hits all three alike; best of each.
  Result mj, se, imp;
  auto keep = [](Result& best, const Result& r) { if (r.steps_per_s > best.steps_per_s) best = r; };
  for (int r = 0; r < runs; ++r) {
    const bool prof = profile && r == runs - 1;
    keep(mj, run_mujoco(path, steps, 1));
    keep(se, run_ours(m, Integrator::SemiImplicitEuler, steps, 1, iterations, vtol, prof));
    keep(imp, run_ours(m, Integrator::ImplicitFast, steps, 1, iterations, vtol, prof));
  }
  std::printf("%-44s %10s %9s %7s %8s %10s\n", "", "steps/s", "contacts", "sweeps", "torso z", "vs MuJoCo");
  std::printf("%-44s %10.0f %9.2f %7s %8.3f %10s\n", "MuJoCo 2.2.2 mj_step (Euler, Newton solver)", mj.steps_per_s,
              mj.contacts, "-", mj.min_z, "1.00");
  std::printf("%-44s %10.0f %9.2f %7.1f %8.3f %10.2f\n", "ContactStepper semi-implicit + impl. damping",
              se.steps_per_s, se.contacts, se.sweeps, se.min_z, se.steps_per_s / mj.steps_per_s);
  std::printf("%-44s %10.0f %9.2f %7.1f %8.3f %10.2f\n", "ContactStepper implicit-fast", imp.steps_per_s,
              imp.contacts, imp.sweeps, imp.min_z, imp.steps_per_s / mj.steps_per_s);
  // Throughput on every host thread: one humanoid per thread, best of `runs`.
  const int threads = Kokkos::DefaultHostExecutionSpace::concurrency();
  double po = 0, pm = 0;
  for (int r = 0; r < runs; ++r) {
    pm = std::max(pm, parallel_mujoco(path, threads, steps));
    po = std::max(po, parallel_ours(m, threads, steps, iterations));
  }
  std::printf("%d humanoids on %d threads (total steps/s): MuJoCo %.0f, implicit-fast %.0f (%.2fx MuJoCo; %.2fx our 1-thread rate)\n",
              threads, threads, pm, po, po / pm, po / imp.steps_per_s);
  bench::CsvRows csv(csv_path, "run,engine,humanoids,threads,steps_per_s,contacts_per_step,pgs_sweeps_per_step,vs_mujoco");
  csv.row("\"MuJoCo 2.2.2 mj_step\"", "mujoco", 1, 1, mj.steps_per_s, mj.contacts, "", 1.0);
  csv.row("\"semi-implicit Euler + implicit joint damping\"", "splatsim", 1, 1, se.steps_per_s, se.contacts, se.sweeps,
          se.steps_per_s / mj.steps_per_s);
  csv.row("implicit-fast", "splatsim", 1, 1, imp.steps_per_s, imp.contacts, imp.sweeps, imp.steps_per_s / mj.steps_per_s);
  csv.row("\"MuJoCo 2.2.2 mj_step\"", "mujoco", threads, threads, pm, "", "", 1.0);
  csv.row("implicit-fast", "splatsim", threads, threads, po, "", "", po / pm);
  return 0;
}
