#pragma once
// One projected Gauss-Seidel update of a contact's three rows (normal n, tangents t1, t2), in
// the "half-solve" form the rigid contact solvers share (ContactStepper on the host, the
// batch kernel's ground contacts): u = sum_rows Y lambda is kept, so a row's velocity is
// c + Yd . u over the contact's nn dofs (idx), and an impulse change dl adds Y dl to u.
//   normal:  lambda_n <- max(0, lambda_n + (b_n - v_n) / W_n)
//   tangent: lambda_t <- lambda_t + (b_t - v_t) / W_t each, after v_t has taken the normal
//            change (G = W_tn); the pair is then scaled back onto the disc |lambda_t| <= mu lambda_n
// friction = false: the normal row alone (split impulse's pseudo-velocity pass).
// change / vchange: running maxima of |d lambda| and |d lambda| W (the solvers' stopping tests).
#include "backends/kokkos_compat.hpp"

namespace splatsim::rigid {

// y, yd: the three rows' Y and Yd (nn each, rows after one another); W, c, b: 3 each (c may
// be the zero row); G: 2; lam: 3 (in/out); u: nv (in/out).
KOKKOS_INLINE_FUNCTION void pgs_contact_update(int nn, const int* idx, const double* y, const double* yd,
                                               const double* W, const double* G, const double* c, const double* b,
                                               double mu, bool friction, double* lam, double* u, double& change,
                                               double& vchange) {
  const double *y0 = y, *y1 = y0 + nn, *y2 = y1 + nn;
  const double *d0 = yd, *d1 = d0 + nn, *d2 = d1 + nn;
  if (W[0] <= 0) return;
  double vn = c[0], v1 = c[1], v2 = c[2];
  if (friction)
    for (int q = 0; q < nn; ++q) {
      const double uq = u[idx[q]];
      vn += d0[q] * uq;
      v1 += d1[q] * uq;
      v2 += d2[q] * uq;
    }
  else
    for (int q = 0; q < nn; ++q) vn += d0[q] * u[idx[q]];
  const double ln = kmath::max(0.0, lam[0] + (b[0] - vn) / W[0]), dl = ln - lam[0];
  lam[0] = ln;
  change = kmath::max(change, kmath::abs(dl));
  vchange = kmath::max(vchange, kmath::abs(dl) * W[0]);
  double dt1 = 0, dt2 = 0;
  if (friction) {
    v1 += G[0] * dl;  // the tangent velocities after the normal update
    v2 += G[1] * dl;
    double t1 = lam[1] + (W[1] > 0 ? (b[1] - v1) / W[1] : 0.0);
    double t2 = lam[2] + (W[2] > 0 ? (b[2] - v2) / W[2] : 0.0);
    const double lim = mu * ln, tn = kmath::sqrt(t1 * t1 + t2 * t2);
    if (tn > lim) {
      const double sc = tn > 0 ? lim / tn : 0.0;
      t1 *= sc;
      t2 *= sc;
    }
    dt1 = t1 - lam[1];
    dt2 = t2 - lam[2];
    lam[1] = t1;
    lam[2] = t2;
    change = kmath::max(change, kmath::max(kmath::abs(dt1), kmath::abs(dt2)));
    vchange = kmath::max(vchange, kmath::max(kmath::abs(dt1) * W[1], kmath::abs(dt2) * W[2]));
  }
  if (dt1 != 0 || dt2 != 0)
    for (int q = 0; q < nn; ++q) u[idx[q]] += y0[q] * dl + y1[q] * dt1 + y2[q] * dt2;
  else if (dl != 0)
    for (int q = 0; q < nn; ++q) u[idx[q]] += y0[q] * dl;
}

}  // namespace splatsim::rigid
