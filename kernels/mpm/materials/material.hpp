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
// Optional traits (absent: the default in brackets), read through kStoresF / kGaussiansDeform:
//   stores_F          [true] false: the material's only kinematic state is the volume ratio
//                     J = det F (a fluid). Its particles get no F (Particles::J instead) and it
//                     provides the J-form of the contract in place of the F-form above:
//                       kirchhoff(p, J, C, s)   Kirchhoff stress from J and the APIC gradient C
//                                               (its own viscous part included; `viscous` false)
//                       project(p, J_trial, s)  after J_trial = J (1 + dt tr C) in G2P
//                       energy_density(p, J, s)
//                       start_J(v, pressure)    host: the J that holds `pressure` (the inverse
//                                               equation of state), for the start state
//                       hydrostatic_start(v)    host: the fraction of the hydrostatic pressure
//                                               its particles start with (0: J = 1)
//   gaussians_deform  [true] false: its exported Gaussians keep their isotropic rest shape (the
//                     radius of the particle's rest volume) instead of following F Sigma F^T
//                     (fluids, whose F is not kept, and granular media, whose F is not a shape).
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

namespace detail {
// A trait's value where the material declares it (int beats long in overload resolution), else
// the default. Plain SFINAE: no <type_traits> in device headers.
template <class M>
constexpr auto stores_F_of(int) -> decltype(bool(M::stores_F)) { return M::stores_F; }
template <class M>
constexpr bool stores_F_of(long) { return true; }
template <class M>
constexpr auto gaussians_deform_of(int) -> decltype(bool(M::gaussians_deform)) { return M::gaussians_deform; }
template <class M>
constexpr bool gaussians_deform_of(long) { return true; }
}  // namespace detail

// Whether particles of M keep a deformation gradient F (else only J).
template <class M>
constexpr bool kStoresF = detail::stores_F_of<M>(0);
// Whether M's exported Gaussians are deformed by F (else the isotropic rest shape).
template <class M>
constexpr bool kGaussiansDeform = detail::gaussians_deform_of<M>(0);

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
