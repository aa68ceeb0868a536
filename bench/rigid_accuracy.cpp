// Accuracy versus run time for the rigid-body integrators (issue 5, "show what accuracy costs
// in time"). Two cases:
//  1. the conservative double pendulum (dm_control acrobot.xml, damping removed), from
//     q = (1.2, -0.7) rad, v = (0.5, -1.0) rad/s: error of q after 1 s against RK4 at
//     dt = 1e-5 s, and the largest relative energy error over 10 s;
//  2. a 10-link hinge chain (1 kg, 0.1 m links) under stiff PD control (kp = 1e3 N m/rad,
//     kd = 1 N m s/rad per joint; the fastest modes near 10^3 rad/s) released from 0.05 rad per
//     joint: error of q after 1 s against RK4 at dt = 1e-5 s, or "unstable".
// For every integrator and dt the wall time of the run (1 thread; median of 5 repeats).
// Usage: bench_rigid_accuracy [--csv FILE]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "rigid/integrator.hpp"
#include "rigid/mjcf_loader.hpp"

using namespace splatsim::rigid;

namespace {

const char* kNames[4] = {"explicit_euler", "semi_implicit_euler", "implicit_fast", "rk4"};

ArticulationModel chain(int n) {
  ArticulationModel m;
  m.body_names = {"world"};
  m.body_link = {-1};
  for (int i = 0; i < n; ++i) {
    Link L;
    L.parent = i - 1;
    L.body = i + 1;
    L.type = JointType::Hinge;
    L.axis = V3{{0, 1, 0}};
    L.pos = V3{{0, 0, i == 0 ? 0.0 : -0.1}};
    L.mass = 1.0;
    L.com = V3{{0, 0, -0.05}};
    for (int k = 0; k < 3; ++k) L.inertia(k, k) = 1e-3;
    m.links.push_back(L);
    m.link_names.push_back("j" + std::to_string(i));
    m.body_names.push_back("b" + std::to_string(i));
    m.body_link.push_back(i);
  }
  m.finalize_addresses();
  return m;
}

struct Case {
  std::string name;
  ArticulationModel model;
  std::vector<double> q0, v0;
  double kp = 0, kd = 0;
  bool energy = false;
};

struct Run {
  bool stable = true;
  std::vector<double> q;  // at 1 s
  double energy_error = 0;
  double seconds = 0;
};

double total_energy(const ArticulationModel& m, const std::vector<double>& q, const std::vector<double>& v) {
  return kinetic_energy(m, q, v) + potential_energy(m, q);
}

Run integrate(const Case& c, Integrator kind, double dt, double duration, bool measure_energy) {
  ArticulationIntegrator integ(c.model, kind);
  integ.dt = dt;
  for (PdController& p : integ.pd) {
    p.kp = c.kp;
    p.kd = c.kd;
  }
  Run r;
  std::vector<double> q = c.q0, v = c.v0;
  const double e0 = measure_energy ? total_energy(c.model, q, v) : 0;
  const double scale = measure_energy ? std::abs(e0 - potential_energy(c.model, {M_PI, 0.0})) : 1;
  const long steps = std::lround(duration / dt);
  const auto t0 = std::chrono::steady_clock::now();
  for (long s = 0; s < steps; ++s) {
    if (!integ.step(q, v) || !std::isfinite(q[0]) || std::abs(v[0]) > 1e6) {
      r.stable = false;
      break;
    }
    if (measure_energy && s % 10 == 9)
      r.energy_error = std::max(r.energy_error, std::abs(total_energy(c.model, q, v) - e0) / scale);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.q = q;
  return r;
}

double median_seconds(const Case& c, Integrator kind, double dt) {
  std::vector<double> t;
  for (int k = 0; k < 5; ++k) t.push_back(integrate(c, kind, dt, 1.0, false).seconds);
  std::sort(t.begin(), t.end());
  return t[2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string csv;
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
  std::vector<Case> cases(2);
  cases[0].name = "double_pendulum";
  cases[0].model = load_mjcf(std::string(SPLATSIM_BENCH_SHARED_DIR) + "/data/robots/dm_control_acrobot/acrobot.xml").model;
  for (Link& L : cases[0].model.links) L.damping = 0;
  cases[0].q0 = {1.2, -0.7};
  cases[0].v0 = {0.5, -1.0};
  cases[0].energy = true;
  cases[1].name = "stiff_pd_chain10";
  cases[1].model = chain(10);
  cases[1].q0.assign(10, 0.05);
  cases[1].v0.assign(10, 0.0);
  cases[1].kp = 1e3;
  cases[1].kd = 1;

  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "case,integrator,dt_s,stable,q_error_rad,energy_error_rel,wall_s_per_sim_s\n";
  }
  const double dts[] = {1e-2, 4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4};
  for (const Case& c : cases) {
    const Run ref = integrate(c, Integrator::RK4, 1e-5, 1.0, false);
    std::printf("\n%s (reference: RK4 at dt = 1e-5 s)\n%-20s %9s %12s %12s %14s\n", c.name.c_str(), "integrator", "dt [s]",
                "|q-q_ref|", "max dE/E", "wall s/sim s");
    for (int k = 0; k < 4; ++k)
      for (double dt : dts) {
        const Integrator kind = static_cast<Integrator>(k);
        const Run r = integrate(c, kind, dt, 1.0, false);
        double err = 0;
        if (r.stable)
          for (std::size_t i = 0; i < r.q.size(); ++i) err = std::max(err, std::abs(r.q[i] - ref.q[i]));
        const double energy = c.energy && r.stable ? integrate(c, kind, dt, 10.0, true).energy_error : NAN;
        const double secs = median_seconds(c, kind, dt);
        if (r.stable && c.energy)
          std::printf("%-20s %9.2e %12.3e %12.3e %14.3e\n", kNames[k], dt, err, energy, secs);
        else if (r.stable)
          std::printf("%-20s %9.2e %12.3e %12s %14.3e\n", kNames[k], dt, err, "-", secs);
        else
          std::printf("%-20s %9.2e %12s %12s %14.3e\n", kNames[k], dt, "unstable", "-", secs);
        if (out) out << c.name << "," << kNames[k] << "," << dt << "," << r.stable << "," << err << "," << energy << "," << secs << "\n";
      }
  }
  return 0;
}
