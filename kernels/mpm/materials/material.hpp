#pragma once
// What every MPM material (kernels/mpm/materials/<name>.hpp) provides, and the list of them.
//
// A material is a struct with
//   name                        its `model` name in [object.material]
//   keys[], num_keys            its own scene keys (besides `model` and `density`), with ranges
//   state_slots                 scalars of per-particle plastic state (0: none allocated)
//   Params<T>                   what its kernels need, made once per object by params(values)
//   params(const double* v)     from the key values (in `keys` order)
//   wave_speed(v, density)      the fastest wave, m/s: bounds the explicit time step
//   init_state(p, s)            the state of a fresh particle (F = I)
//   kirchhoff(p, F, s)          Kirchhoff stress tau = P F^T for P2G
//   project(p, F_trial, s)      the return mapping after the F update in G2P (may change s)
//   energy_density(p, F, s)     stored energy per rest volume (diagnostics)
//   viscous                     true if Params has `eta` (Pa s): P2G adds the Kelvin-Voigt
//                               Kirchhoff stress J eta (C + C^T) with C the APIC velocity gradient
//   viscosity(v)                that eta from the key values (0: none), for the time step
//                               (explicit diffusion: dt <= cfl dx^2 rho / (6 eta))
// The driver launches each kernel once per range of one material, so the particle loops never
// branch on the material; a particle's state is its row of Particles::plastic.
#include "kernels/math/small_matrix.hpp"

namespace splatsim::mpm {

constexpr double kUnbounded = 1e300;

// A scene key of a material: allowed range [lo, hi] (open ends where *_open), required or with
// a default. Plain data, so it can sit in a device header.
struct MaterialKey {
  const char* name;
  const char* unit;
  double lo, hi;
  bool lo_open, hi_open;
  bool required;
  double default_value;
};

// Length of a kernel's register copy of a particle's state (at least 1: no empty arrays).
template <class M>
constexpr int kStateArray = M::state_slots > 0 ? M::state_slots : 1;

template <class... Ms>
struct MaterialList {
  static constexpr int size = sizeof...(Ms);
};

// Calls f(M{}) for the index-th material of the list (host side, once per range).
template <class F, class M, class... Rest>
auto with_material_at(MaterialList<M, Rest...>, int index, F&& f) {
  if constexpr (sizeof...(Rest) == 0) {
    return f(M{});
  } else {
    if (index == 0) return f(M{});
    return with_material_at(MaterialList<Rest...>{}, index - 1, static_cast<F&&>(f));
  }
}

// Calls f(M{}) for every material of the list, in order.
template <class F, class... Ms>
void for_each_material(MaterialList<Ms...>, F&& f) {
  (f(Ms{}), ...);
}

}  // namespace splatsim::mpm
