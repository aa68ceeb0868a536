#pragma once
// Reductions over particles for guards, tests and the energy budget (not in the hot loop).
#include "kernels/mpm/state.hpp"

namespace splatsim::mpm {

// Index of the first particle in [begin, end) (all of material Model) with a non-finite x, v,
// C or deformation state (F, or J for the F-less materials); -1 if none.
template <class Model, class Exec, class T, class Device>
int first_nonfinite(const Exec& exec, int begin, int end, const Particles<T, Device>& p) {
  const auto x = p.x;
  const auto v = p.v;
  const auto F = p.F;
  const auto J = p.J;
  const int j_begin = p.j_begin;
  const auto C = p.C;
  const int none = end;
  int first = none;
  Kokkos::parallel_reduce(
      "splatsim::mpm::first_nonfinite", Kokkos::RangePolicy<Exec>(exec, begin, end),
      KOKKOS_LAMBDA(const int pi, int& lo) {
        const auto& Fv = F;  // captured outside the if constexpr (nvcc)
        const auto& Jv = J;
        const int jb = j_begin;
        (void)Fv;
        (void)Jv;
        (void)jb;
        T s = T(0);
        for (int a = 0; a < 3; ++a) {
          s += x(pi, a) + v(pi, a);
          for (int b = 0; b < 3; ++b) s += C(pi, a, b);
        }
        if constexpr (kStoresF<Model>) {
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) s += Fv(pi, a, b);
        } else {
          s += Jv(pi - jb);
        }
        if (!kmath::isfinite(s) && pi < lo) lo = pi;
      },
      Kokkos::Min<int>(first));
  return first >= none ? -1 : first;  // the Min reducer starts from INT_MAX, not from `none`
}

// Total elastic energy sum_p V0 Psi(F_p) (or Psi(J_p)), J.
template <class Model, class Exec, class T, class Device>
double elastic_energy(const Exec& exec, int begin, int end, const Particles<T, Device>& p,
                      const typename Model::template Params<T>& mp) {
  const auto F = p.F;
  const auto J = p.J;
  const int j_begin = p.j_begin;
  const auto vol0 = p.vol0;
  const auto plastic = p.plastic;
  double e = 0;
  Kokkos::parallel_reduce(
      "splatsim::mpm::elastic_energy", Kokkos::RangePolicy<Exec>(exec, begin, end),
      KOKKOS_LAMBDA(const int pi, double& sum) {
        const auto& Fv = F;  // captured outside the if constexpr (nvcc)
        const auto& Jv = J;
        const int jb = j_begin;
        (void)Fv;
        (void)Jv;
        (void)jb;
        const auto& mpv = mp;
        const T v0 = vol0(pi);
        T state[kStateArray<Model>] = {};
        for (int k = 0; k < Model::state_slots; ++k) state[k] = plastic(pi, k);
        if constexpr (kStoresF<Model>) {
          Mat3<T> Fp;
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) Fp(a, b) = Fv(pi, a, b);
          sum += double(v0 * Model::energy_density(mpv, Fp, state));
        } else {
          sum += double(v0 * Model::energy_density(mpv, Jv(pi - jb), state));
        }
      },
      e);
  return e;
}

// Mass-weighted sums: out[0] = mass, out[1..3] = momentum, out[4] = kinetic energy,
// out[5..7] = sum m x (for the centre of mass and potential energy).
template <class Exec, class T, class Device>
void particle_moments(const Exec& exec, const Particles<T, Device>& p, double out[8]) {
  const auto x = p.x;
  const auto v = p.v;
  const auto mass = p.mass;
  for (int c = 0; c < 8; ++c) {
    double s = 0;
    Kokkos::parallel_reduce(
        "splatsim::mpm::particle_moments", Kokkos::RangePolicy<Exec>(exec, 0, p.size()),
        KOKKOS_LAMBDA(const int pi, double& sum) {
          const double m = mass(pi);
          double val = 0;
          if (c == 0) val = m;
          else if (c < 4) val = m * v(pi, c - 1);
          else if (c == 4) val = 0.5 * m * (v(pi, 0) * v(pi, 0) + v(pi, 1) * v(pi, 1) + v(pi, 2) * v(pi, 2));
          else val = m * x(pi, c - 5);
          sum += val;
        },
        s);
    out[c] = s;
  }
}

}  // namespace splatsim::mpm
