#pragma once
// Rigid-body dynamics in reduced coordinates (SPEC §5.1), Featherstone spatial algebra in
// double. Spatial vectors are [angular; linear], expressed in a link's frame at its origin.
//  - forward_kinematics: link poses (parent->link transform and link->world pose) and the
//    joint motion subspaces S (6 x nv per link, in the link frame);
//  - rnea: inverse dynamics tau = M qacc + C qdot + g - J^T f_ext; with qacc = 0 the bias h;
//  - crba: joint-space inertia M(q) (row-major nv x nv, armature on the diagonal).
// The inner routines take raw arrays and plain structs (no std:: containers, no allocation)
// and are KOKKOS_INLINE_FUNCTION so that one articulation can run per thread/team later;
// host wrappers over containers are in src/rigid/dynamics.hpp.
#include "kernels/rigid/link.hpp"

namespace splatsim::rigid {

struct LinkState {
  M3 R;      // link frame axes in the parent frame (parent->link rotation)
  V3 p;      // link origin in the parent frame
  M3 Rw;     // link frame axes in the world frame
  V3 pw;     // link origin in the world frame
  double S[kMaxDofPerLink][6];  // S[k] = k-th motion-subspace column, link frame
  double cJ[6];                 // joint velocity-product term (free joint only), set by rnea
};

// ---------------------------------------------------------------- small helpers
KOKKOS_INLINE_FUNCTION M3 quat_to_mat(const double* q) {  // w x y z, normalised here
  double w = q[0], x = q[1], y = q[2], z = q[3];
  const double n = kmath::sqrt(w * w + x * x + y * y + z * z);
  if (n > 0) { w /= n; x /= n; y /= n; z /= n; } else { w = 1; }
  M3 R;
  R(0, 0) = 1 - 2 * (y * y + z * z); R(0, 1) = 2 * (x * y - w * z);     R(0, 2) = 2 * (x * z + w * y);
  R(1, 0) = 2 * (x * y + w * z);     R(1, 1) = 1 - 2 * (x * x + z * z); R(1, 2) = 2 * (y * z - w * x);
  R(2, 0) = 2 * (x * z - w * y);     R(2, 1) = 2 * (y * z + w * x);     R(2, 2) = 1 - 2 * (x * x + y * y);
  return R;
}

KOKKOS_INLINE_FUNCTION M3 axis_angle_to_mat(const V3& a, double ang) {  // a unit
  const double h = 0.5 * ang, s = kmath::sin(h);
  const double q[4] = {kmath::cos(h), a[0] * s, a[1] * s, a[2] * s};
  return quat_to_mat(q);
}

// Rotation matrix -> unit quaternion (w x y z, w >= 0).
KOKKOS_INLINE_FUNCTION void mat_to_quat(const M3& R, double* q) {
  const double tr = R(0, 0) + R(1, 1) + R(2, 2);
  if (tr > 0) {
    const double s = kmath::sqrt(tr + 1.0) * 2;
    q[0] = 0.25 * s; q[1] = (R(2, 1) - R(1, 2)) / s; q[2] = (R(0, 2) - R(2, 0)) / s; q[3] = (R(1, 0) - R(0, 1)) / s;
  } else if (R(0, 0) > R(1, 1) && R(0, 0) > R(2, 2)) {
    const double s = kmath::sqrt(1.0 + R(0, 0) - R(1, 1) - R(2, 2)) * 2;
    q[0] = (R(2, 1) - R(1, 2)) / s; q[1] = 0.25 * s; q[2] = (R(0, 1) + R(1, 0)) / s; q[3] = (R(0, 2) + R(2, 0)) / s;
  } else if (R(1, 1) > R(2, 2)) {
    const double s = kmath::sqrt(1.0 + R(1, 1) - R(0, 0) - R(2, 2)) * 2;
    q[0] = (R(0, 2) - R(2, 0)) / s; q[1] = (R(0, 1) + R(1, 0)) / s; q[2] = 0.25 * s; q[3] = (R(1, 2) + R(2, 1)) / s;
  } else {
    const double s = kmath::sqrt(1.0 + R(2, 2) - R(0, 0) - R(1, 1)) * 2;
    q[0] = (R(1, 0) - R(0, 1)) / s; q[1] = (R(0, 2) + R(2, 0)) / s; q[2] = (R(1, 2) + R(2, 1)) / s; q[3] = 0.25 * s;
  }
  if (q[0] < 0) for (int k = 0; k < 4; ++k) q[k] = -q[k];
}

KOKKOS_INLINE_FUNCTION V3 mtv(const M3& R, const V3& x) {  // R^T x
  return V3{{R(0, 0) * x[0] + R(1, 0) * x[1] + R(2, 0) * x[2], R(0, 1) * x[0] + R(1, 1) * x[1] + R(2, 1) * x[2],
             R(0, 2) * x[0] + R(1, 2) * x[1] + R(2, 2) * x[2]}};
}

// Motion vector from parent to child coordinates: [R^T w; R^T (v + w x p)].
KOKKOS_INLINE_FUNCTION void motion_to_child(const LinkState& s, const double* m, double* out) {
  const V3 w{{m[0], m[1], m[2]}}, v{{m[3], m[4], m[5]}};
  const V3 wc = mtv(s.R, w), vc = mtv(s.R, v + cross(w, s.p));
  for (int k = 0; k < 3; ++k) { out[k] = wc[k]; out[3 + k] = vc[k]; }
}

// Force vector from child to parent coordinates: f_p = R f; n_p = R n + p x f_p.
KOKKOS_INLINE_FUNCTION void force_to_parent(const LinkState& s, const double* f, double* out) {
  const V3 n{{f[0], f[1], f[2]}}, l{{f[3], f[4], f[5]}};
  const V3 lp = s.R * l, np = s.R * n + cross(s.p, lp);
  for (int k = 0; k < 3; ++k) { out[k] = np[k]; out[3 + k] = lp[k]; }
}

KOKKOS_INLINE_FUNCTION void cross_motion(const double* a, const double* b, double* out) {  // a x b
  const V3 w{{a[0], a[1], a[2]}}, v{{a[3], a[4], a[5]}}, bw{{b[0], b[1], b[2]}}, bv{{b[3], b[4], b[5]}};
  const V3 o1 = cross(w, bw), o2 = cross(w, bv) + cross(v, bw);
  for (int k = 0; k < 3; ++k) { out[k] = o1[k]; out[3 + k] = o2[k]; }
}

KOKKOS_INLINE_FUNCTION void cross_force(const double* a, const double* f, double* out) {  // a x* f
  const V3 w{{a[0], a[1], a[2]}}, v{{a[3], a[4], a[5]}}, n{{f[0], f[1], f[2]}}, l{{f[3], f[4], f[5]}};
  const V3 o1 = cross(w, n) + cross(v, l), o2 = cross(w, l);
  for (int k = 0; k < 3; ++k) { out[k] = o1[k]; out[3 + k] = o2[k]; }
}

// Spatial inertia of a link (about its origin, link frame) times a motion vector.
KOKKOS_INLINE_FUNCTION void inertia_times(const Link& L, const double* m, double* out) {
  const V3 w{{m[0], m[1], m[2]}}, v{{m[3], m[4], m[5]}};
  const V3 c = L.com;
  // n = Ic w + m c x (v + w x c);  l = m (v + w x c)
  const V3 vc = v + cross(w, c);
  const V3 l = L.mass * vc;
  const V3 n = L.inertia * w + cross(c, l);
  for (int k = 0; k < 3; ++k) { out[k] = n[k]; out[3 + k] = l[k]; }
}

// 6x6 spatial inertia matrix (row-major) of a link about its origin.
KOKKOS_INLINE_FUNCTION void inertia_matrix(const Link& L, double* I6) {
  for (int j = 0; j < 6; ++j) {
    double e[6] = {0, 0, 0, 0, 0, 0}, col[6];
    e[j] = 1;
    inertia_times(L, e, col);
    for (int i = 0; i < 6; ++i) I6[i * 6 + j] = col[i];
  }
}

// ---------------------------------------------------------------- forward kinematics
KOKKOS_INLINE_FUNCTION void forward_kinematics(const Link* links, int n, const double* qpos, LinkState* st) {
  for (int i = 0; i < n; ++i) {
    const Link& L = links[i];
    LinkState& s = st[i];
    M3 Rj = identity3<double>();
    V3 pj{{0, 0, 0}};
    for (int k = 0; k < kMaxDofPerLink; ++k)
      for (int r = 0; r < 6; ++r) s.S[k][r] = 0;
    switch (L.type) {
      case JointType::Fixed: break;
      case JointType::Hinge: {
        Rj = axis_angle_to_mat(L.axis, qpos[L.qadr] - L.ref);
        pj = L.jpos - Rj * L.jpos;
        const V3 pa = cross(L.jpos, L.axis);
        for (int r = 0; r < 3; ++r) { s.S[0][r] = L.axis[r]; s.S[0][3 + r] = pa[r]; }
        break;
      }
      case JointType::Slide: {
        pj = (qpos[L.qadr] - L.ref) * L.axis;
        for (int r = 0; r < 3; ++r) s.S[0][3 + r] = L.axis[r];
        break;
      }
      case JointType::Ball: {
        Rj = quat_to_mat(qpos + L.qadr);
        pj = L.jpos - Rj * L.jpos;
        for (int k = 0; k < 3; ++k) {
          V3 e{{0, 0, 0}};
          e[k] = 1;
          const V3 pa = cross(L.jpos, e);
          for (int r = 0; r < 3; ++r) { s.S[k][r] = e[r]; s.S[k][3 + r] = pa[r]; }
        }
        break;
      }
      case JointType::Free: {
        Rj = quat_to_mat(qpos + L.qadr + 3);
        pj = V3{{qpos[L.qadr], qpos[L.qadr + 1], qpos[L.qadr + 2]}};
        // dofs 0-2: linear velocity of the origin along the parent (world) axes.
        for (int k = 0; k < 3; ++k)
          for (int r = 0; r < 3; ++r) s.S[k][3 + r] = Rj(k, r);  // R^T e_k = row k of R
        for (int k = 0; k < 3; ++k) s.S[3 + k][k] = 1;
        break;
      }
    }
    const M3 Rt = quat_to_mat(L.quat);
    s.R = Rt * Rj;
    s.p = L.pos + Rt * pj;
    if (L.parent < 0) {
      s.Rw = s.R;
      s.pw = s.p;
    } else {
      const LinkState& ps = st[L.parent];
      s.Rw = ps.Rw * s.R;
      s.pw = ps.pw + ps.Rw * s.p;
    }
  }
}

// ---------------------------------------------------------------- RNEA
// work: 3*n spatial vectors (v, a, f). qacc may be null (= 0); fext may be null, else n
// spatial forces acting on each link, in the link frame at its origin.
// tau (nv) = M qacc + C qdot + g - sum_i J_i^T fext_i, M with armature (as crba returns it).
KOKKOS_INLINE_FUNCTION void rnea(const Link* links, int n, LinkState* st, const double* qvel, const double* qacc,
                                 const V3& gravity, const double* fext, double (*work)[6], double* tau) {
  double (*v)[6] = work;
  double (*a)[6] = work + n;
  double (*f)[6] = work + 2 * n;
  for (int i = 0; i < n; ++i) {
    const Link& L = links[i];
    LinkState& s = st[i];
    double vp[6] = {0, 0, 0, 0, 0, 0}, ap[6] = {0, 0, 0, -gravity[0], -gravity[1], -gravity[2]};
    if (L.parent >= 0)
      for (int r = 0; r < 6; ++r) { vp[r] = v[L.parent][r]; ap[r] = a[L.parent][r]; }
    motion_to_child(s, vp, v[i]);
    motion_to_child(s, ap, a[i]);
    double vJ[6] = {0, 0, 0, 0, 0, 0};
    for (int k = 0; k < L.nv; ++k)
      for (int r = 0; r < 6; ++r) {
        vJ[r] += s.S[k][r] * qvel[L.dadr + k];
        if (qacc) a[i][r] += s.S[k][r] * qacc[L.dadr + k];
      }
    for (int r = 0; r < 6; ++r) { v[i][r] += vJ[r]; s.cJ[r] = 0; }
    if (L.type == JointType::Free) {
      // S's linear columns R^T e_k turn with the body: c_J = [0; -w x v_b].
      const V3 w{{vJ[0], vJ[1], vJ[2]}}, vb{{vJ[3], vJ[4], vJ[5]}};
      const V3 c = cross(w, vb);
      for (int r = 0; r < 3; ++r) s.cJ[3 + r] = -c[r];
    }
    double vx[6];
    cross_motion(v[i], vJ, vx);
    for (int r = 0; r < 6; ++r) a[i][r] += vx[r] + s.cJ[r];
    double Iv[6], Ia[6], vxIv[6];
    inertia_times(L, v[i], Iv);
    inertia_times(L, a[i], Ia);
    cross_force(v[i], Iv, vxIv);
    for (int r = 0; r < 6; ++r) f[i][r] = Ia[r] + vxIv[r] - (fext ? fext[6 * i + r] : 0.0);
  }
  for (int i = n - 1; i >= 0; --i) {
    const Link& L = links[i];
    for (int k = 0; k < L.nv; ++k) {
      double t = 0;
      for (int r = 0; r < 6; ++r) t += st[i].S[k][r] * f[i][r];
      tau[L.dadr + k] = t + (qacc ? L.armature * qacc[L.dadr + k] : 0.0);  // M includes armature
    }
    if (L.parent >= 0) {
      double fp[6];
      force_to_parent(st[i], f[i], fp);
      for (int r = 0; r < 6; ++r) f[L.parent][r] += fp[r];
    }
  }
}

// ---------------------------------------------------------------- CRBA
// Ic: n*36 doubles of workspace; M: nv*nv row-major output (fully written).
KOKKOS_INLINE_FUNCTION void crba(const Link* links, int n, const LinkState* st, int nv, double* Ic, double* M) {
  for (int i = 0; i < nv * nv; ++i) M[i] = 0;
  for (int i = 0; i < n; ++i) inertia_matrix(links[i], Ic + 36 * i);
  // Composite inertias, leaves to root: Ic_p += X^T Ic X (X: parent->child motion map).
  for (int i = n - 1; i >= 0; --i) {
    const int p = links[i].parent;
    if (p < 0) continue;
    const double* C = Ic + 36 * i;
    double* P = Ic + 36 * p;
    // Columns of Ic X: for each parent-frame unit motion e_j, X e_j in child coords, then
    // Ic (X e_j) is a child force; map it to the parent with X^T.
    for (int j = 0; j < 6; ++j) {
      double e[6] = {0, 0, 0, 0, 0, 0}, xe[6], f[6], fp[6];
      e[j] = 1;
      motion_to_child(st[i], e, xe);
      for (int r = 0; r < 6; ++r) {
        double t = 0;
        for (int c = 0; c < 6; ++c) t += C[r * 6 + c] * xe[c];
        f[r] = t;
      }
      force_to_parent(st[i], f, fp);
      for (int r = 0; r < 6; ++r) P[r * 6 + j] += fp[r];
    }
  }
  for (int i = 0; i < n; ++i) {
    const Link& L = links[i];
    const double* C = Ic + 36 * i;
    for (int k = 0; k < L.nv; ++k) {
      double F[6];
      for (int r = 0; r < 6; ++r) {
        double t = 0;
        for (int c = 0; c < 6; ++c) t += C[r * 6 + c] * st[i].S[k][c];
        F[r] = t;
      }
      const int col = L.dadr + k;
      for (int kk = 0; kk < L.nv; ++kk) {
        double t = 0;
        for (int r = 0; r < 6; ++r) t += st[i].S[kk][r] * F[r];
        M[(L.dadr + kk) * nv + col] = t;
      }
      int j = i;
      while (links[j].parent >= 0) {
        double Fp[6];
        force_to_parent(st[j], F, Fp);
        for (int r = 0; r < 6; ++r) F[r] = Fp[r];
        j = links[j].parent;
        const Link& J = links[j];
        for (int kk = 0; kk < J.nv; ++kk) {
          double t = 0;
          for (int r = 0; r < 6; ++r) t += st[j].S[kk][r] * F[r];
          M[(J.dadr + kk) * nv + col] = t;
          M[col * nv + J.dadr + kk] = t;
        }
      }
    }
  }
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < links[i].nv; ++k) M[(links[i].dadr + k) * (nv + 1)] += links[i].armature;
}

}  // namespace splatsim::rigid
