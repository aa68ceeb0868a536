#pragma once
// Sand: Drucker-Prager elastoplasticity in Hencky strain with the return mapping of Klar et al.
// 2016 ("Drucker-Prager elastoplasticity for sand animation", SIGGRAPH; Sec. 7 and Alg. 2),
// on the SVD of F = U diag(s) V^T with the Hencky strain eps = log s:
//   elastic (St. Venant-Kirchhoff in Hencky strain)
//     Psi = mu |eps|^2 + lambda/2 (tr eps)^2,   tau = U diag(2 mu eps + lambda tr eps) U^T
//   yield surface (cone in Kirchhoff stress, apex at the hydrostatic tension p_t = c cot phi)
//     |dev tau|_F + alpha (tr tau - 3 p_t) <= 0,   alpha = sqrt(2/3) 2 sin phi / (3 - sin phi)
//   (alpha and p_t match the Mohr-Coulomb cone of friction angle phi and cohesion c in triaxial
//   compression; c = 0 is Klar's cohesionless cone). With e = eps - p_t/(3K) (K the bulk
//   modulus) shifted so the apex is at e = 0, plus the volume correction v_c/3 (below):
//     case II  tr e >= 0 (volume expansion): return to the apex, s_new = exp(p_t/(3K)) (= 1 for c = 0)
//     dgamma = |e^| + alpha (3 lambda + 2 mu)/(2 mu) tr e,  e^ = dev e
//     case I   dgamma <= 0: inside the cone, elastic
//     case III otherwise: e_new = e - dgamma e^/|e^| (volume-preserving return onto the cone)
//   hardening (Klar 7.3): q += |eps_trial - eps_new|_F (= dgamma in case III, the distance to
//     the apex in case II), friction angle phi(q) = h0 + (h1 q - h3) exp(-h2 q) (degrees; the
//     key friction_angle is h0; h1 = h2 = h3 = 0: a constant friction angle)
//   volume correction (Tampubolon et al. 2017, Sec. 4.3.3): the log-volume a return to the
//     apex throws away, v_c += beta (tr eps - 3 p_t/(3K)), is stored (>= 0; a compression that
//     still ends at the apex uses part of it), and later compression uses it up first
//     (e += v_c/3 before the cases above; cases I and III then reset v_c to 0), so sand that
//     spread apart and comes back together is not pushed apart again (no volume gain).
// State slots: [0] q (hardening state, log strain), [1] v_c (volume correction, >= 0),
// [2..7] the Kirchhoff stress of the returned F_E (xx yy zz xy xz yz), which project() has from
// its SVD anyway: P2G's kirchhoff() reads it instead of taking a second SVD per particle-step
// (F changes only through project(); a fresh particle has F = I and tau = 0).
// The return always rebuilds F = U diag(s_new) V^T with positive s_new, so an inverted trial
// comes back un-inverted; a case-I trial with v_c = 0 and det F > 0 is returned bit for bit.
// Exported Gaussians keep their rest shape: a grain's look does not stretch with the continuum.
#include "kernels/math/exp_small.hpp"
#include "kernels/math/log_spd.hpp"
#include "kernels/math/svd3.hpp"
#include "kernels/mpm/materials/hencky_stvk.hpp"
#include "kernels/mpm/materials/material.hpp"

namespace splatsim::mpm {

struct DruckerPrager {
  static constexpr const char* name = "sand";
  static constexpr MaterialKey keys[] = {
      {"youngs_modulus", "Pa", 0, kUnbounded, true, false, false, 3.537e5},
      {"poisson_ratio", "-", -1, 0.5, true, true, false, 0.3},
      {"friction_angle", "degrees", 0, 90, true, true, false, 30},
      {"cohesion", "Pa", 0, kUnbounded, false, false, false, 0},
      {"hardening_h1", "degrees", 0, kUnbounded, false, false, false, 0},
      {"hardening_h2", "-", 0, kUnbounded, false, false, false, 0},
      {"hardening_h3", "degrees", 0, 90, false, true, false, 0},
      {"volume_correction", "-", 0, 1, false, false, false, 1},
  };
  static constexpr int num_keys = 8;
  static constexpr int state_slots = 8;
  static constexpr bool viscous = false;
  static constexpr bool gaussians_deform = false;

  template <class T>
  struct Params {
    T mu, lambda;      // Lame parameters, Pa
    T h0, h1, h3;      // hardening law, radians (h0 = friction angle)
    T h2;              // hardening decay, per unit q
    T cohesion;        // Mohr-Coulomb cohesion c, Pa
    T beta;            // volume correction fraction
    bool hardening;    // h1, h2 or h3 non-zero; else alpha0 and apex0 hold for every q
    T alpha0, apex0;   // cone slope and apex strain of the constant friction angle h0
  };
  static double lame_mu(double E, double nu) { return E / (2 * (1 + nu)); }
  static double lame_lambda(double E, double nu) { return E * nu / ((1 + nu) * (1 - 2 * nu)); }
  template <class T>
  static Params<T> params(const double* v) {
    const double rad = 3.14159265358979323846 / 180;
    Params<T> p{T(lame_mu(v[0], v[1])), T(lame_lambda(v[0], v[1])), T(v[2] * rad), T(v[4] * rad), T(v[6] * rad),
                T(v[5]), T(v[3]), T(v[7]), v[4] != 0 || v[5] != 0 || v[6] != 0, T(0), T(0)};
    p.alpha0 = alpha_of(p.h0);
    p.apex0 = apex_strain(p, p.h0);
    return p;
  }
  static double viscosity(const double*) { return 0; }
  static double wave_speed(const double* v, double density) {
    return kmath::sqrt((lame_lambda(v[0], v[1]) + 2 * lame_mu(v[0], v[1])) / density);
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static void init_state(const Params<T>&, T* s) {
    for (int k = 0; k < state_slots; ++k) s[k] = T(0);  // q, v_c, and tau(F = I) = 0
  }

  // Hencky strain of a singular value; the floor keeps a (never expected) collapsed or
  // inverted direction finite.
  template <class T>
  KOKKOS_INLINE_FUNCTION static T hencky(T s) {
    return kmath::log(kmath::fmax(kmath::fabs(s), T(1e-4)));
  }

  // Friction angle (radians) at hardening state q, kept inside (0, 90) degrees.
  template <class T>
  KOKKOS_INLINE_FUNCTION static T friction_angle(const Params<T>& p, T q) {
    const T phi = p.h0 + (p.h1 * q - p.h3) * kmath::exp(-p.h2 * q);
    return kmath::clamp(phi, T(1e-4), T(1.57));
  }
  template <class T>
  KOKKOS_INLINE_FUNCTION static T alpha_of(T phi) {
    const T sp = kmath::sin(phi);
    return T(0.81649658092772603) * T(2) * sp / (T(3) - sp);  // sqrt(2/3) 2 sin / (3 - sin)
  }
  // Hencky strain of each principal direction at the apex: p_t / (3K) = c cot(phi) / (3 lambda + 2 mu).
  template <class T>
  KOKKOS_INLINE_FUNCTION static T apex_strain(const Params<T>& p, T phi) {
    return p.cohesion > T(0) ? p.cohesion * kmath::cos(phi) / (kmath::sin(phi) * (T(3) * p.lambda + T(2) * p.mu)) : T(0);
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static T energy_density(const Params<T>& p, const Mat3<T>& F, const T*) {
    const Svd3<T> d = svd3(F);
    return hencky_stvk::energy(p.mu, p.lambda, hencky(d.s[0]), hencky(d.s[1]), hencky(d.s[2]));
  }

  // tau = U diag(2 mu eps + lambda tr eps) U^T from the SVD of F and its Hencky strain.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> stress(const Params<T>& p, const Mat3<T>& U, const T* eps) {
    return hencky_stvk::kirchhoff(p.mu, p.lambda, U, eps[0], eps[1], eps[2]);
  }
  // The Kirchhoff stress of any F (tests, diagnostics); P2G uses the cached one below.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> stress_of(const Params<T>& p, const Mat3<T>& F) {
    const Svd3<T> d = svd3(F);
    const T e[3] = {hencky(d.s[0]), hencky(d.s[1]), hencky(d.s[2])};
    return stress(p, d.U, e);
  }

  // Kirchhoff stress of the particle's F for P2G: the one project() stored with it.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> kirchhoff(const Params<T>&, const Mat3<T>&, const T* s) {
    return hencky_stvk::load_symmetric(s + 2);
  }
  template <class T>
  KOKKOS_INLINE_FUNCTION static void store_stress(const Mat3<T>& tau, T* s) {
    hencky_stvk::store_symmetric(tau, s + 2);
  }

  // The whole return without an SVD, for trials whose Hencky strain the series of log_spd.hpp
  // covers (|log(F F^T)| up to ~0.4: every sand particle that is not flying apart). Every case
  // keeps the principal axes of b = F F^T, so it works on the strain tensor eps = log(b) / 2:
  // tr eps and dev eps give the cases, eps_new is eps shifted along I and dev eps, the new
  // F = exp(eps_new - eps) F (exp_small.hpp; = U diag(exp(eps_new)) V^T of the SVD path) and
  // tau = mu 2 eps_new + lambda tr eps_new I. False, state untouched: take the SVD.
  template <class T>
  KOKKOS_INLINE_FUNCTION static bool project_without_svd(const Params<T>& p, const Mat3<T>& F, T alpha, T apex,
                                                         T* state, Mat3<T>& Fn) {
    if (!(det(F) > T(0))) return false;
    Mat3<T> L;
    if (!log_spd_near_identity(mul_abt(F, F), L)) return false;
    const Mat3<T> eps = T(0.5) * L;
    const T vc = state[1];
    const T tr_eps = trace(eps);
    const T tr = tr_eps - T(3) * apex + vc;  // tr e
    Mat3<T> dev = eps;
    for (int k = 0; k < 3; ++k) dev(k, k) -= tr_eps / T(3);
    Mat3<T> eps_new;
    T vc_new = T(0);
    if (tr >= T(0)) {  // case II: the apex
      eps_new = apex * identity3<T>();
      vc_new = kmath::fmax(T(0), vc + p.beta * (tr_eps - T(3) * apex));
    } else {
      const T hn = kmath::sqrt(ddot(dev, dev));
      const T dgamma = hn + alpha * (T(3) * p.lambda + T(2) * p.mu) / (T(2) * p.mu) * tr;
      if (dgamma <= T(0) && vc == T(0)) {  // case I, nothing to correct: the trial as it is
        store_stress(hencky_stvk::kirchhoff_from_log(p.mu, p.lambda, L), state);
        Fn = F;
        return true;
      }
      eps_new = eps;
      for (int k = 0; k < 3; ++k) eps_new(k, k) += vc / T(3);
      if (dgamma > T(0)) eps_new = eps_new - (dgamma / hn) * dev;  // case III: onto the cone
    }
    Mat3<T> E;
    if (!exp_small_symmetric(eps_new - eps, E)) return false;
    Fn = E * F;
    const Mat3<T> dq = eps - eps_new;
    state[0] += kmath::sqrt(ddot(dq, dq));
    state[1] = vc_new;
    store_stress(hencky_stvk::kirchhoff_from_log(p.mu, p.lambda, T(2) * eps_new), state);
    return true;
  }

  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> project(const Params<T>& p, const Mat3<T>& F_trial, T* state) {
    T alpha = p.alpha0, apex = p.apex0;
    if (p.hardening) {
      const T phi = friction_angle(p, state[0]);
      alpha = alpha_of(phi);
      apex = apex_strain(p, phi);
    }
    Mat3<T> Fn;
    if (project_without_svd(p, F_trial, alpha, apex, state, Fn)) return Fn;
    return project_with_svd(p, F_trial, alpha, apex, state);
  }

  // The return on the SVD of F (Klar Alg. 2 as written): any trial, inverted or far stretched.
  template <class T>
  KOKKOS_INLINE_FUNCTION static Mat3<T> project_with_svd(const Params<T>& p, const Mat3<T>& F_trial, T alpha, T apex,
                                                          T* state) {
    const Svd3<T> d = svd3(F_trial);
    const T eps[3] = {hencky(d.s[0]), hencky(d.s[1]), hencky(d.s[2])};
    const T vc = state[1];
    T e[3];
    for (int k = 0; k < 3; ++k) e[k] = eps[k] - apex + vc / T(3);
    const T tr = e[0] + e[1] + e[2];
    T out[3];
    if (tr >= T(0)) {  // case II: expansion beyond the apex
      for (int k = 0; k < 3; ++k) out[k] = apex;
      state[1] = vc + p.beta * (eps[0] + eps[1] + eps[2] - T(3) * apex);
      if (state[1] < T(0)) state[1] = T(0);
    } else {
      const T m = tr / T(3);
      const T h[3] = {e[0] - m, e[1] - m, e[2] - m};
      const T hn = kmath::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
      const T dgamma = hn + alpha * (T(3) * p.lambda + T(2) * p.mu) / (T(2) * p.mu) * tr;
      if (dgamma <= T(0)) {  // case I: inside the cone
        if (vc == T(0) && d.s[2] > T(0)) {
          store_stress(stress(p, d.U, eps), state);
          return F_trial;
        }
        for (int k = 0; k < 3; ++k) out[k] = e[k] + apex;
      } else {  // case III: back onto the cone along the deviatoric direction
        const T f = dgamma / hn;
        for (int k = 0; k < 3; ++k) out[k] = e[k] - f * h[k] + apex;
      }
      state[1] = T(0);
    }
    const T dq0 = eps[0] - out[0], dq1 = eps[1] - out[1], dq2 = eps[2] - out[2];
    state[0] += kmath::sqrt(dq0 * dq0 + dq1 * dq1 + dq2 * dq2);
    store_stress(stress(p, d.U, out), state);
    const T s[3] = {kmath::exp(out[0]), kmath::exp(out[1]), kmath::exp(out[2])};
    Mat3<T> Fn;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) Fn(a, b) = d.U(a, 0) * s[0] * d.V(b, 0) + d.U(a, 1) * s[1] * d.V(b, 1) +
                                             d.U(a, 2) * s[2] * d.V(b, 2);
    return Fn;
  }
};

}  // namespace splatsim::mpm
