#pragma once
// Metal: von Mises elastoplasticity with linear isotropic hardening, St. Venant–Kirchhoff in
// Hencky strain for the elastic part (Klár et al. 2016 §4 for the Hencky model; the radial
// return is the classical one of Simo & Hughes 1998 §3.3, written on the SVD of F as in the
// MPM literature). F is the elastic part F_E; with F_E = U diag(s) V^T and eps = log s,
//   Psi = mu |eps|^2 + lambda/2 (tr eps)^2,   tau = U diag(2 mu eps + lambda tr eps) U^T.
// Yield: |dev tau| <= sqrt(2/3) (yield_stress + H alpha), alpha the accumulated equivalent
// plastic strain (state slot 0). The return scales the deviatoric Hencky strain back onto the
// surface along its own direction, keeping tr eps, so det F_E (the volume) is unchanged:
// plastic flow is isochoric, as in metals. Optional Kelvin-Voigt damping as fixed_corotated.
// The return has the SVD of the new F_E, so it also stores that F_E's Kirchhoff stress (slots
// 1-6) and P2G's kirchhoff() reads it: one SVD per particle-step, not two, and none where the
// strain series of log_spd.hpp converge (project_without_svd: the same return on strain tensors).
#include "kernels/math/exp_small.hpp"
#include "kernels/math/log_spd.hpp"
#include "kernels/math/svd3.hpp"
#include "kernels/mpm/materials/hencky_stvk.hpp"
#include "kernels/mpm/materials/material.hpp"

namespace splatsim::mpm {

struct VonMises {
  static constexpr const char* name = "von_mises";
  static constexpr MaterialKey keys[] = {
      {"youngs_modulus", "Pa", 0, kUnbounded, true, false, true, 0},
      {"poisson_ratio", "-", -1, 0.5, true, true, true, 0},
      {"yield_stress", "Pa", 0, kUnbounded, true, false, true, 0},
      {"hardening_modulus", "Pa", 0, kUnbounded, false, false, false, 0},
      {"damping", "Pa s", 0, kUnbounded, false, false, false, 0},
  };
  static constexpr int num_keys = 5;
  // alpha (accumulated equivalent plastic strain, -), then tau of F_E (xx yy zz xy xz yz, Pa).
  static constexpr int state_slots = 7;
  static constexpr bool viscous = true;

  template <class T>
  struct Params {
    T mu, lambda;  // Lame parameters, Pa
    T yield;       // initial yield stress (uniaxial, von Mises), Pa
    T hardening;   // linear isotropic hardening modulus H: yield + H alpha, Pa
    T eta;         // Kelvin-Voigt damping viscosity, Pa s
  };
  static double lame_mu(double E, double nu) { return E / (2 * (1 + nu)); }
  static double lame_lambda(double E, double nu) { return E * nu / ((1 + nu) * (1 - 2 * nu)); }
  template <class T>
  static Params<T> params(const double* v) {
    return {T(lame_mu(v[0], v[1])), T(lame_lambda(v[0], v[1])), T(v[2]), T(v[3]), T(v[4])};
  }
  static double viscosity(const double* v) { return v[4]; }
  static double wave_speed(const double* v, double density) {
    return kmath::sqrt((lame_lambda(v[0], v[1]) + 2 * lame_mu(v[0], v[1])) / density);
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static void init_state(const Params<T>&, T* s) {
    for (int k = 0; k < state_slots; ++k) s[k] = T(0);  // alpha = 0, tau(F = I) = 0
  }

  // Hencky strain of F: log of its singular values. An inverted or collapsed F (s <= 0, only
  // reachable through a violent step) is read as strongly compressed, so the stress pushes back.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Vec3<T> hencky(const Vec3<T>& s) {
    const T floor = T(1e-4);
    return vec3(kmath::log(kmath::fmax(s[0], floor)), kmath::log(kmath::fmax(s[1], floor)),
                kmath::log(kmath::fmax(s[2], floor)));
  }

  // The current yield radius in deviatoric Kirchhoff stress: sqrt(2/3) (yield + H alpha).
  template <class T>
  KOKKOS_INLINE_FUNCTION static T yield_radius(const Params<T>& p, T alpha) {
    return kmath::sqrt(T(2) / T(3)) * (p.yield + p.hardening * alpha);
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static T energy_density(const Params<T>& p, const Mat3<T>& F, const T*) {
    const Vec3<T> e = hencky(svd3(F).s);
    return hencky_stvk::energy(p.mu, p.lambda, e[0], e[1], e[2]);
  }

  // First Piola-Kirchhoff stress P = U diag((2 mu eps + lambda tr eps) / s) V^T (tests).
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> piola(const Params<T>& p, const Mat3<T>& F) {
    const Svd3<T> d = svd3(F);
    const Vec3<T> e = hencky(d.s);
    const T tr = e[0] + e[1] + e[2];
    Mat3<T> Ud = d.U;
    for (int i = 0; i < 3; ++i) {
      const T w = (T(2) * p.mu * e[i] + p.lambda * tr) / d.s[i];
      for (int r = 0; r < 3; ++r) Ud(r, i) *= w;
    }
    return mul_abt(Ud, d.V);
  }

  // Kirchhoff stress tau = P F^T = U diag(2 mu eps_i + lambda tr eps) U^T from U and eps.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> stress(const Params<T>& p, const Mat3<T>& U, const Vec3<T>& e) {
    return hencky_stvk::kirchhoff(p.mu, p.lambda, U, e[0], e[1], e[2]);
  }
  // The Kirchhoff stress of any F (tests, diagnostics); P2G uses the cached one below.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> stress_of(const Params<T>& p, const Mat3<T>& F) {
    const Svd3<T> d = svd3(F);
    return stress(p, d.U, hencky(d.s));
  }
  // Kirchhoff stress of the particle's F for P2G: the one project() stored with it.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> kirchhoff(const Params<T>&, const Mat3<T>&, const T* s) {
    return hencky_stvk::load_symmetric(s + 1);
  }
  template <class T>
  KOKKOS_INLINE_FUNCTION static void store_stress(const Mat3<T>& tau, T* s) {
    hencky_stvk::store_symmetric(tau, s + 1);
  }

  // Radial return: inside the yield surface F_trial is kept as it is; outside, the deviatoric
  // Hencky strain shrinks along itself by dgamma = (2 mu |dev eps| - r(alpha)) / (2 mu + 2H/3),
  // which lands on the hardened surface r(alpha + sqrt(2/3) dgamma) exactly (linear hardening).
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> project(const Params<T>& p, const Mat3<T>& F_trial, T* state) {
    Mat3<T> Fn;
    if (project_without_svd(p, F_trial, state, Fn)) return Fn;
    return project_with_svd(p, F_trial, state);
  }

  // The return without an SVD where the strain series converge (log_spd.hpp; a metal's elastic
  // strain is far inside): the radial return keeps the principal axes of F F^T, so with
  // eps = log(F F^T) / 2 the new strain is eps - (dgamma / |dev eps|) dev eps and
  // F_new = exp(eps_new - eps) F (exp_small.hpp). False, state untouched: take the SVD.
  template <class T>
  KOKKOS_INLINE_FUNCTION static bool project_without_svd(const Params<T>& p, const Mat3<T>& F, T* state, Mat3<T>& Fn) {
    if (!(det(F) > T(0))) return false;
    Mat3<T> L;
    if (!log_spd_near_identity(mul_abt(F, F), L)) return false;
    Mat3<T> dev = T(0.5) * L;
    const T mean = trace(dev) / T(3);
    for (int k = 0; k < 3; ++k) dev(k, k) -= mean;
    const T dev_norm = kmath::sqrt(ddot(dev, dev));
    const T excess = T(2) * p.mu * dev_norm - yield_radius(p, state[0]);
    if (!(excess > T(0))) {
      store_stress(hencky_stvk::kirchhoff_from_log(p.mu, p.lambda, L), state);
      Fn = F;
      return true;
    }
    const T dgamma = excess / (T(2) * p.mu + T(2) / T(3) * p.hardening);
    const Mat3<T> step = (-dgamma / dev_norm) * dev;  // eps_new - eps
    Mat3<T> E;
    if (!exp_small_symmetric(step, E)) return false;
    state[0] += kmath::sqrt(T(2) / T(3)) * dgamma;
    store_stress(hencky_stvk::kirchhoff_from_log(p.mu, p.lambda, L + T(2) * step), state);
    Fn = E * F;
    return true;
  }

  // The radial return on the SVD of F: any trial, inverted or far stretched.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> project_with_svd(const Params<T>& p, const Mat3<T>& F_trial, T* state) {
    const Svd3<T> d = svd3(F_trial);
    const Vec3<T> e = hencky(d.s);
    const T mean = (e[0] + e[1] + e[2]) / T(3);
    const Vec3<T> dev = vec3(e[0] - mean, e[1] - mean, e[2] - mean);
    const T dev_norm = norm(dev);
    const T excess = T(2) * p.mu * dev_norm - yield_radius(p, state[0]);
    if (!(excess > T(0))) {  // elastic (NaN falls through unchanged to the guard)
      store_stress(stress(p, d.U, e), state);
      return F_trial;
    }
    const T dgamma = excess / (T(2) * p.mu + T(2) / T(3) * p.hardening);
    state[0] += kmath::sqrt(T(2) / T(3)) * dgamma;
    const T keep = T(1) - dgamma / dev_norm;  // in [0, 1): dev_norm > 0 when excess > 0
    const Vec3<T> e_new = vec3(mean + keep * dev[0], mean + keep * dev[1], mean + keep * dev[2]);
    store_stress(stress(p, d.U, e_new), state);
    Mat3<T> Ud = d.U;
    for (int i = 0; i < 3; ++i) {
      const T s_new = kmath::exp(e_new[i]);
      for (int r = 0; r < 3; ++r) Ud(r, i) *= s_new;
    }
    return mul_abt(Ud, d.V);
  }
};

}  // namespace splatsim::mpm
