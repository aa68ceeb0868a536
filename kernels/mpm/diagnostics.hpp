#pragma once
// Reductions over particles for guards, tests and the energy budget (not in the hot loop).
#include "kernels/diagnostics/particle_moments.hpp"
#include "kernels/mpm/g2p.hpp"
#include "kernels/mpm/state.hpp"

namespace splatsim::mpm {

// Index of the first particle in [begin, end) (all of material Model) whose volume ratio J
// (det F, or J) is <= 0 (`inverted`) or in (0, kCollapsedJ) (not `inverted`); -1 if none.
template <class Model, class Exec, class T, class Device>
int first_degenerate(const Exec& exec, int begin, int end, const Particles<T, Device>& p, bool inverted) {
  const auto F = p.F;
  const auto J = p.J;
  const int j_begin = p.j_begin;
  const T collapsed_J = T(kCollapsedJ);
  const int none = end;
  int first = none;
  Kokkos::parallel_reduce(
      "splatsim::mpm::first_degenerate", Kokkos::RangePolicy<Exec>(exec, begin, end),
      KOKKOS_LAMBDA(const int pi, int& lo) {
        const auto& Fv = F;  // captured outside the if constexpr (nvcc)
        const auto& Jv = J;
        const int jb = j_begin;
        (void)Fv;
        (void)Jv;
        (void)jb;
        T Jp;
        if constexpr (kStoresF<Model>) {
          Mat3<T> Fp;
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) Fp(a, b) = Fv(pi, a, b);
          Jp = det(Fp);
        } else {
          Jp = Jv(pi - jb);
        }
        const bool hit = inverted ? Jp <= T(0) : (Jp > T(0) && Jp < collapsed_J);
        if (hit && pi < lo) lo = pi;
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

// Mass, momentum, kinetic energy and sum m x of the particles (kernels/diagnostics).
template <class Exec, class T, class Device>
void particle_moments(const Exec& exec, const Particles<T, Device>& p, double out[8]) {
  splatsim::particle_moments(exec, p.size(), p.x, p.v, p.mass, out);
}

}  // namespace splatsim::mpm
