#pragma once
// Factorisations of the joint-space inertia M (nv x nv, symmetric positive definite,
// row-major) for the rigid-body integrators (SPEC §5.1). Raw arrays, in place, no
// allocation, KOKKOS_INLINE_FUNCTION so one articulation can run per thread/team.
//  - Dense LDL^T: A = L D L^T, L unit lower triangular stored strictly below the diagonal,
//    D on the diagonal (the upper triangle is left untouched).
//  - Featherstone's sparse LTDL (RBDA §6.5): A = L^T D L with L unit lower triangular whose
//    off-diagonal entries L(k, i) are non-zero only where dof i is an ancestor of dof k in
//    the tree, so there is no fill-in and the cost is O(nv d^2) (d = tree depth). `parent`
//    is the dof parent array from dof_parents(): parent[k] < k, -1 at a root. Only the
//    entries A(k, i) with i an ancestor of k (and the diagonal) are read and overwritten.
// Both return false (and leave A partly overwritten) on a pivot <= 0 (not positive definite).
#include "backends/kokkos_compat.hpp"

namespace splatsim::rigid {

// ---------------------------------------------------------------- dense LDL^T
KOKKOS_INLINE_FUNCTION bool ldlt_factor(double* A, int n) {
  for (int j = 0; j < n; ++j) {
    double d = A[j * n + j];
    for (int k = 0; k < j; ++k) d -= A[j * n + k] * A[j * n + k] * A[k * n + k];
    if (!(d > 0)) return false;
    A[j * n + j] = d;
    for (int i = j + 1; i < n; ++i) {
      double s = A[i * n + j];
      for (int k = 0; k < j; ++k) s -= A[i * n + k] * A[j * n + k] * A[k * n + k];
      A[i * n + j] = s / d;
    }
  }
  return true;
}

// Solves (L D L^T) x = b in place (x holds b on entry), LD from ldlt_factor.
KOKKOS_INLINE_FUNCTION void ldlt_solve(const double* LD, int n, double* x) {
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < i; ++k) x[i] -= LD[i * n + k] * x[k];
  for (int i = 0; i < n; ++i) x[i] /= LD[i * n + i];
  for (int i = n - 1; i >= 0; --i)
    for (int k = i + 1; k < n; ++k) x[i] -= LD[k * n + i] * x[k];
}

// ---------------------------------------------------------------- tree (dof parent) array
// parent[d] for each of the nv dofs: the previous dof of the same joint (ball/free), else the
// last dof of the nearest ancestor link that has dofs, else -1.
KOKKOS_INLINE_FUNCTION void dof_parents(const Link* links, int n, int* parent) {
  for (int i = 0; i < n; ++i) {
    const Link& L = links[i];
    if (L.nv == 0) continue;
    int p = L.parent;
    while (p >= 0 && links[p].nv == 0) p = links[p].parent;
    parent[L.dadr] = p >= 0 ? links[p].dadr + links[p].nv - 1 : -1;
    for (int k = 1; k < L.nv; ++k) parent[L.dadr + k] = L.dadr + k - 1;
  }
}

// ---------------------------------------------------------------- sparse LTDL (Featherstone)
KOKKOS_INLINE_FUNCTION bool ltdl_factor(double* A, int n, const int* parent) {
  for (int k = n - 1; k >= 0; --k) {
    const double dk = A[k * n + k];
    if (!(dk > 0)) return false;
    for (int i = parent[k]; i >= 0; i = parent[i]) {
      const double a = A[k * n + i] / dk;
      for (int j = i; j >= 0; j = parent[j]) A[i * n + j] -= a * A[k * n + j];
      A[k * n + i] = a;
    }
  }
  return n == 0 || A[0] > 0;
}

// Solves (L^T D L) x = b in place, LD from ltdl_factor.
KOKKOS_INLINE_FUNCTION void ltdl_solve(const double* LD, int n, const int* parent, double* x) {
  for (int i = n - 1; i >= 0; --i)  // L^T y = b
    for (int j = parent[i]; j >= 0; j = parent[j]) x[j] -= LD[i * n + j] * x[i];
  for (int i = 0; i < n; ++i) x[i] /= LD[i * n + i];
  for (int i = 0; i < n; ++i)  // L x = z
    for (int j = parent[i]; j >= 0; j = parent[j]) x[i] -= LD[i * n + j] * x[j];
}

}  // namespace splatsim::rigid
