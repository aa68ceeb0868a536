#pragma once
// Time integration of articulated rigid bodies in reduced coordinates (SPEC §5.1, issue 5).
// State: qpos (nq) and qvel (nv) with MuJoCo's conventions (model.hpp): a ball joint's
// quaternion is advanced by its body-frame angular velocity, q <- q (x) exp(w dt / 2); a free
// joint's position by its world-frame linear velocity, its quaternion as a ball's
// (mj_integratePos).
//
// Generalised force at a state (q, v):
//   f(q, v) = tau + tau_pd - h(q, v) - D v - K (q - springref) + sum_i J_i^T fext_i
// with h the RNEA bias (C v + g), D / K the joint damping / stiffness (hinge and slide dofs
// for K; damping on every dof), tau_pd = kp (q* - q) + kd (v* - v) per dof (PdController;
// kp acts on hinge/slide dofs only, kd on every dof), fext per link in the link frame at its
// origin, [torque; force] (rnea's convention: the interface the particle couplers use).
// Integrators:
//   ExplicitEuler:     a = M^-1 f(q, v);  q' = q (+) dt v;  v' = v + dt a
//   SemiImplicitEuler: a = M^-1 f(q, v);  v' = v + dt a;    q' = q (+) dt v'
//                      (euler_implicit_damping: (M + dt D_joint) a = f, MuJoCo's mjINT_EULER)
//   ImplicitFast:      (M + dt (D + kd) + dt^2 (K + kp)) dv = dt (f(q, v) - dt (K + kp) v);
//                      v' = v + dv;  q' = q (+) dt v'  (linearly implicit in damping,
//                      stiffness and PD: backward Euler for those terms, Baraff-Witkin; the
//                      -dt K v term evaluates the springs at q + dt v' — without it the
//                      velocity an implicit step builds up is never taken out by the springs.
//                      Velocity-product (Coriolis) terms stay explicit, as in MuJoCo's
//                      implicitfast; MuJoCo's own treats damping only, not stiffness)
//   RK4:               classical 4-stage Runge-Kutta on (q, v), positions through the
//                      velocity weights as mj_RK4 does (q (+) dt sum_j A_ij v_j)
// M is factorised with Featherstone's sparse LTDL on the dof tree, or dense LDL^T.
// The inner routines take raw arrays and a StepWork of caller-owned buffers (no allocation)
// and are KOKKOS_INLINE_FUNCTION; the ArticulationIntegrator host class (src/rigid/integrator.hpp)
// owns the buffers.
#include "kernels/rigid/dynamics.hpp"
#include "kernels/rigid/ldlt.hpp"

namespace splatsim::rigid {

enum class Integrator : int { ExplicitEuler = 0, SemiImplicitEuler = 1, ImplicitFast = 2, RK4 = 3 };

// Per-dof PD controller: tau = kp (q_target - q) + kd (qd_target - qdot).
struct PdController {
  double q_target = 0, qd_target = 0, kp = 0, kd = 0;
};

// Model and settings of one articulation for the step routines (raw view).
struct StepConfig {
  const Link* links = nullptr;
  int n = 0, nq = 0, nv = 0;
  V3 gravity{{0, 0, -9.81}};
  double dt = 0.002;
  Integrator integrator = Integrator::ImplicitFast;
  bool euler_implicit_damping = false;  // SemiImplicitEuler only
  bool dense = false;                   // dense LDL^T instead of the sparse LTDL
  const int* dof_parent = nullptr;      // nv, from dof_parents()
  // Inputs, each optional (null = zero / none):
  const double* tau = nullptr;           // nv applied generalised forces (actuators)
  const double* fext = nullptr;          // 6 n external spatial forces, link frames
  const PdController* pd = nullptr;      // nv
  const double* springref = nullptr;     // nv (read at hinge/slide dofs), default 0
};

// Caller-owned buffers (sizes in the comments; step_work_doubles() sums the doubles).
struct StepWork {
  LinkState* st;  // n
  double (*sv)[6];  // 3 n
  double* Ic;     // 36 n
  double* M;      // nv * nv
  double* f;      // nv
  double* q0;     // nq (RK4)
  double* v0;     // nv (RK4)
  double* sumv;   // nv (RK4)
  double* suma;   // nv (RK4)
  double* kv;     // nv (RK4 stage velocity)
  double* ka;     // nv (RK4 stage acceleration)
};

// Doubles a StepWork needs besides its n LinkStates (sv, Ic, M, f, q0, v0, sumv, suma, kv, ka).
KOKKOS_INLINE_FUNCTION constexpr int step_work_doubles(int n, int nq, int nv) {
  return 18 * n + 36 * n + nv * nv + nq + 6 * nv;
}

// Carves a StepWork out of n LinkStates `st` and step_work_doubles(n, nq, nv) doubles at `p`.
KOKKOS_INLINE_FUNCTION StepWork carve_step_work(LinkState* st, double* p, int n, int nq, int nv) {
  StepWork w;
  w.st = st;
  w.sv = reinterpret_cast<double(*)[6]>(p); p += 18 * n;
  w.Ic = p; p += 36 * n;
  w.M = p; p += nv * nv;
  w.f = p; p += nv;
  w.q0 = p; p += nq;
  w.v0 = p; p += nv;
  w.sumv = p; p += nv;
  w.suma = p; p += nv;
  w.kv = p; p += nv;
  w.ka = p;
  return w;
}

// ---------------------------------------------------------------- quaternions
KOKKOS_INLINE_FUNCTION void quat_mul(const double* a, const double* b, double* o) {
  const double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  const double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  const double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  const double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  o[0] = w; o[1] = x; o[2] = y; o[3] = z;
}

// q <- normalise(q) (x) quat(axis w/|w|, angle |w| h)  (MuJoCo's mju_quatIntegrate).
KOKKOS_INLINE_FUNCTION void quat_integrate(double* q, const double* w, double h) {
  const double nw = kmath::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  double r[4] = {1, 0, 0, 0};
  if (nw > 1e-15) {
    const double half = 0.5 * nw * h, s = kmath::sin(half) / nw;
    r[0] = kmath::cos(half); r[1] = w[0] * s; r[2] = w[1] * s; r[3] = w[2] * s;
  }
  const double nq = kmath::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  double qn[4] = {1, 0, 0, 0};
  if (nq > 1e-15) for (int k = 0; k < 4; ++k) qn[k] = q[k] / nq;
  quat_mul(qn, r, q);
}

// qpos <- qpos (+) h qvel for all joints (mj_integratePos).
KOKKOS_INLINE_FUNCTION void integrate_qpos(const Link* links, int n, double* qpos, const double* qvel, double h) {
  for (int i = 0; i < n; ++i) {
    const Link& L = links[i];
    double* q = qpos + L.qadr;
    const double* v = qvel + L.dadr;
    switch (L.type) {
      case JointType::Fixed: break;
      case JointType::Hinge:
      case JointType::Slide: q[0] += h * v[0]; break;
      case JointType::Ball: quat_integrate(q, v, h); break;
      case JointType::Free:
        for (int k = 0; k < 3; ++k) q[k] += h * v[k];
        quat_integrate(q + 3, v + 3, h);
        break;
    }
  }
}

// ---------------------------------------------------------------- forces and accelerations
// Fills w.st (forward kinematics at qpos) and f = f(qpos, qvel) (see the header comment).
KOKKOS_INLINE_FUNCTION void generalized_force(const StepConfig& c, const double* qpos, const double* qvel,
                                              const StepWork& w, double* f) {
  forward_kinematics(c.links, c.n, qpos, w.st);
  rnea(c.links, c.n, w.st, qvel, nullptr, c.gravity, c.fext, w.sv, f);  // h - J^T fext
  for (int i = 0; i < c.nv; ++i) f[i] = (c.tau ? c.tau[i] : 0.0) - f[i];
  for (int i = 0; i < c.n; ++i) {
    const Link& L = c.links[i];
    for (int k = 0; k < L.nv; ++k) {
      const int d = L.dadr + k;
      double t = -L.damping * qvel[d];
      const bool scalar = L.type == JointType::Hinge || L.type == JointType::Slide;
      if (scalar) t -= L.stiffness * (qpos[L.qadr] - (c.springref ? c.springref[d] : 0.0));
      if (c.pd) {
        const PdController& p = c.pd[d];
        if (scalar) t += p.kp * (p.q_target - qpos[L.qadr]);
        t += p.kd * (p.qd_target - qvel[d]);
      }
      f[d] += t;
    }
  }
}

// M (+ dscale (D + kd) + kscale (K + kp) on the diagonal) into w.M and factorise it; returns
// false if not positive definite. `damping_only`: D from joint damping only (no kd, no K).
KOKKOS_INLINE_FUNCTION bool factor_mass(const StepConfig& c, const StepWork& w, double dscale, double kscale,
                                        bool damping_only) {
  crba(c.links, c.n, w.st, c.nv, w.Ic, w.M);
  if (dscale != 0 || kscale != 0)
    for (int i = 0; i < c.n; ++i) {
      const Link& L = c.links[i];
      for (int k = 0; k < L.nv; ++k) {
        const int d = L.dadr + k;
        double D = L.damping, K = 0;
        if (!damping_only) {
          if (L.type == JointType::Hinge || L.type == JointType::Slide) K = L.stiffness;
          if (c.pd) {
            D += c.pd[d].kd;
            if (L.type == JointType::Hinge || L.type == JointType::Slide) K += c.pd[d].kp;
          }
        }
        w.M[d * (c.nv + 1)] += dscale * D + kscale * K;
      }
    }
  return c.dense ? ldlt_factor(w.M, c.nv) : ltdl_factor(w.M, c.nv, c.dof_parent);
}

KOKKOS_INLINE_FUNCTION void solve_mass(const StepConfig& c, const StepWork& w, double* x) {
  if (c.dense) ldlt_solve(w.M, c.nv, x);
  else ltdl_solve(w.M, c.nv, c.dof_parent, x);
}

// qacc = M^-1 f(qpos, qvel) (forward dynamics, explicit in all forces).
KOKKOS_INLINE_FUNCTION bool forward_dynamics(const StepConfig& c, const double* qpos, const double* qvel,
                                             const StepWork& w, double* qacc) {
  generalized_force(c, qpos, qvel, w, qacc);
  if (!factor_mass(c, w, 0, 0, true)) return false;
  solve_mass(c, w, qacc);
  return true;
}

// The velocity update of semi-implicit Euler or implicit-fast (qvel += dt M^-1 f, or the
// implicit-fast solve below), leaving M (M~) factorised in w.M for contact rows; false if it is
// not positive definite. qpos is not advanced.
KOKKOS_INLINE_FUNCTION bool free_velocity_update(const StepConfig& c, const double* qpos, double* qvel, const StepWork& w) {
  const double h = c.dt;
  const int nv = c.nv;
  generalized_force(c, qpos, qvel, w, w.f);
  if (c.integrator == Integrator::ImplicitFast) {
    // Baraff-Witkin right-hand side h (f - h K v): the spring force at the end-of-step
    // position q + h v', linearised (the exact backward Euler of the linear PD/spring part).
    for (int i = 0; i < c.n; ++i) {
      const Link& L = c.links[i];
      if (L.type != JointType::Hinge && L.type != JointType::Slide) continue;
      const double K = L.stiffness + (c.pd ? c.pd[L.dadr].kp : 0.0);
      w.f[L.dadr] -= h * K * qvel[L.dadr];
    }
    if (!factor_mass(c, w, h, h * h, false)) return false;
    for (int i = 0; i < nv; ++i) w.f[i] *= h;
    solve_mass(c, w, w.f);
    for (int i = 0; i < nv; ++i) qvel[i] += w.f[i];
    return true;
  }
  if (!factor_mass(c, w, c.euler_implicit_damping ? h : 0.0, 0, true)) return false;
  solve_mass(c, w, w.f);
  for (int i = 0; i < nv; ++i) qvel[i] += h * w.f[i];
  return true;
}

// ---------------------------------------------------------------- one step
// Advances qpos/qvel by c.dt; false if M (or M~) was not positive definite (state untouched
// for the Euler variants and implicit-fast).
KOKKOS_INLINE_FUNCTION bool step(const StepConfig& c, double* qpos, double* qvel, const StepWork& w) {
  const double h = c.dt;
  const int nv = c.nv, nq = c.nq;
  switch (c.integrator) {
    case Integrator::ExplicitEuler: {
      if (!forward_dynamics(c, qpos, qvel, w, w.f)) return false;
      integrate_qpos(c.links, c.n, qpos, qvel, h);
      for (int i = 0; i < nv; ++i) qvel[i] += h * w.f[i];
      return true;
    }
    case Integrator::SemiImplicitEuler: {
      if (!free_velocity_update(c, qpos, qvel, w)) return false;
      integrate_qpos(c.links, c.n, qpos, qvel, h);
      return true;
    }
    case Integrator::ImplicitFast: {
      if (!free_velocity_update(c, qpos, qvel, w)) return false;
      integrate_qpos(c.links, c.n, qpos, qvel, h);
      return true;
    }
    case Integrator::RK4: {
      const double A[3] = {0.5, 0.5, 1.0}, B[4] = {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6};
      for (int i = 0; i < nq; ++i) w.q0[i] = qpos[i];
      for (int i = 0; i < nv; ++i) { w.v0[i] = qvel[i]; w.kv[i] = qvel[i]; }
      // Stage 1 at the initial state.
      if (!forward_dynamics(c, qpos, qvel, w, w.ka)) return false;
      for (int i = 0; i < nv; ++i) { w.sumv[i] = B[0] * w.kv[i]; w.suma[i] = B[0] * w.ka[i]; }
      for (int s = 1; s < 4; ++s) {
        // Butcher tableau of the classical RK4 is diagonal: X_s = X_0 + h A_s F_{s-1}.
        for (int i = 0; i < nq; ++i) qpos[i] = w.q0[i];
        for (int i = 0; i < nv; ++i) w.f[i] = A[s - 1] * w.kv[i];
        integrate_qpos(c.links, c.n, qpos, w.f, h);
        for (int i = 0; i < nv; ++i) qvel[i] = w.v0[i] + h * A[s - 1] * w.ka[i];
        for (int i = 0; i < nv; ++i) w.kv[i] = qvel[i];
        if (!forward_dynamics(c, qpos, qvel, w, w.ka)) {
          for (int i = 0; i < nq; ++i) qpos[i] = w.q0[i];
          for (int i = 0; i < nv; ++i) qvel[i] = w.v0[i];
          return false;
        }
        for (int i = 0; i < nv; ++i) { w.sumv[i] += B[s] * w.kv[i]; w.suma[i] += B[s] * w.ka[i]; }
      }
      for (int i = 0; i < nq; ++i) qpos[i] = w.q0[i];
      for (int i = 0; i < nv; ++i) qvel[i] = w.v0[i] + h * w.suma[i];
      integrate_qpos(c.links, c.n, qpos, w.sumv, h);
      return true;
    }
  }
  return false;
}

}  // namespace splatsim::rigid
