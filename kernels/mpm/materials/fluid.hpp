#pragma once
// Weakly compressible Newtonian fluid (the MLS-MPM fluid of Hu et al. 2018, with a Tait
// equation of state). Its only state is the volume ratio J = V / V0, so its particles store no
// F (`stores_F = false`: the J-form of the material contract, material.hpp):
//   G2P   J <- J (1 + dt tr C)                      (C the APIC velocity gradient)
//   EOS   p(J) = K / gamma (J^-gamma - 1)           (Tait in rho / rho0 = 1 / J; gamma = 1:
//                                                    p = K (rho / rho0 - 1), linear in density)
//   P2G   tau = -p J I + J eta (C + C^T - 2/3 tr C I)   (Kirchhoff stress, zero bulk viscosity)
// The APIC C is kept whole for the affine momentum transfer (it carries the rotational and
// shearing part of the flow between steps, so angular momentum is conserved); only its trace
// changes the state, and its deviatoric part makes no elastic stress (a fluid has no shear
// memory), only the viscous stress when eta > 0. K = rho0 c0^2 sets the sound speed c0; a
// weakly compressible fluid wants c0 >= 10 |v|max (density variations <= 1 %).
#include "kernels/mpm/materials/material.hpp"

namespace splatsim::mpm {

struct Fluid {
  static constexpr const char* name = "fluid";
  static constexpr MaterialKey keys[] = {
      {"bulk_modulus", "Pa", 0, kUnbounded, true, false, false, 1e6},
      {"gamma", "-", 1, 15, false, false, false, 7},
      {"viscosity", "Pa s", 0, kUnbounded, false, false, false, 0},
      {"hydrostatic_start", "-", 0, 1, false, false, false, 0},
  };
  static constexpr int num_keys = 4;
  static constexpr int state_slots = 0;
  static constexpr bool stores_F = false;
  static constexpr bool gaussians_deform = false;  // no F: exported as rest-shape spheres
  static constexpr bool viscous = false;  // the driver adds nothing: kirchhoff has the Newtonian term

  template <class T>
  struct Params {
    T bulk;       // K, Pa
    T gamma;      // Tait exponent
    T eta;        // dynamic viscosity, Pa s
    int igamma;   // gamma when it is a whole number (water's 7, the linear 1), else 0: J^-gamma by
                  // multiplications instead of pow (the same for every particle of the range)
  };
  template <class T>
  static Params<T> params(const double* v) {
    const int n = static_cast<int>(v[1]);
    return {T(v[0]), T(v[1]), T(v[2]), double(n) == v[1] ? n : 0};
  }
  static double viscosity(const double* v) { return v[2]; }
  // Sound speed at rest, sqrt(K / rho0) (it grows as J^((1 - gamma) / 2) under compression; the
  // CFL factor covers the few per cent a weakly compressible flow reaches).
  static double wave_speed(const double* v, double density) { return kmath::sqrt(v[0] / density); }

  template <class T>
  KOKKOS_INLINE_FUNCTION static void init_state(const Params<T>&, T*) {}

  // The start state (host): the J of pressure p, J = (1 + gamma p / K)^(-1 / gamma), and the
  // fraction of the hydrostatic pressure rho |g| depth the particles start with.
  static double start_J(const double* v, double pressure) {
    return kmath::pow(1 + v[1] * pressure / v[0], -1 / v[1]);
  }
  static double hydrostatic_start(const double* v) { return v[3]; }

  // J^-gamma.
  template <class T>
  KOKKOS_INLINE_FUNCTION static T inverse_power(const Params<T>& p, T J) {
    if (p.igamma > 0) {
      T r = T(1), b = T(1) / J;
      for (int e = p.igamma; e > 0; e >>= 1, b *= b)
        if (e & 1) r *= b;
      return r;
    }
    return kmath::pow(J, -p.gamma);
  }

  // Pressure from the equation of state, Pa (positive in compression).
  template <class T>
  KOKKOS_INLINE_FUNCTION static T pressure(const Params<T>& p, T J) {
    return p.bulk / p.gamma * (inverse_power(p, J) - T(1));
  }

  // Stored energy per rest volume, Psi(J) with dPsi/dJ = -p(J), Psi(1) = 0:
  //   gamma != 1: K / gamma [(J^(1-gamma) - 1) / (gamma - 1) + J - 1];  gamma = 1: K (J - 1 - ln J).
  template <class T>
  KOKKOS_INLINE_FUNCTION static T energy_density(const Params<T>& p, T J, const T*) {
    const T g = p.gamma;
    if (kmath::fabs(g - T(1)) < T(1e-6)) return p.bulk * (J - T(1) - kmath::log(J));
    return p.bulk / g * ((kmath::pow(J, T(1) - g) - T(1)) / (g - T(1)) + J - T(1));
  }

  // Kirchhoff stress from J and the APIC velocity gradient C.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> kirchhoff(const Params<T>& p, T J, const Mat3<T>& C, const T*) {
    const T je = J * p.eta;
    const T iso = -pressure(p, J) * J - je * (T(2) / T(3)) * trace(C);
    Mat3<T> tau;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) tau(a, b) = je * (C(a, b) + C(b, a));
    tau(0, 0) += iso; tau(1, 1) += iso; tau(2, 2) += iso;
    return tau;
  }

  // No plastic flow: the trial volume ratio is the new one.
  template <class T>
  KOKKOS_INLINE_FUNCTION static T project(const Params<T>&, T J_trial, T*) { return J_trial; }
};

}  // namespace splatsim::mpm
