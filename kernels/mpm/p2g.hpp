#pragma once
// MLS-MPM particle-to-grid: mass, APIC momentum and the MLS-fused stress impulse
//   (mv)_i += N_i [ m v_p + (m C_p - dt V0 (4/dx^2) P F^T) (x_i - x_p) ]
// scattered race-free through a ScatterView (duplicated per thread on OpenMP, atomic on GPUs).
// P F^T is the Kirchhoff stress tau: from F for most materials, from J and C for the F-less ones
// (materials/material.hpp, stores_F).
#include "kernels/mpm/interpolate.hpp"

namespace splatsim::mpm {

// Particles [begin, end) are all of material Model, with parameters mp.
template <class Model, class Exec, class T, class Device, class Scatter>
void p2g(const Exec& exec, int begin, int end, const Particles<T, Device>& p, const Scatter& grid,
         const GridGeom<T>& g, T dt, const typename Model::template Params<T>& mp) {
  const auto x = p.x;
  const auto v = p.v;
  const auto F = p.F;
  const auto J = p.J;
  const int j_begin = p.j_begin;
  const auto C = p.C;
  const auto mass = p.mass;
  const auto vol0 = p.vol0;
  const auto plastic = p.plastic;
  Kokkos::parallel_for(
      "splatsim::mpm::p2g", Kokkos::RangePolicy<Exec>(exec, begin, end), KOKKOS_LAMBDA(const int pi) {
        // A particle whose stencil would leave the grid (only possible for non-finite state,
        // which the guards report) scatters nothing rather than writing out of bounds.
        const T xp[3] = {x(pi, 0), x(pi, 1), x(pi, 2)};
        T gx[3];
        if (!grid_coords(g, xp, gx)) return;
        const Bspline1d<T> bx = quadratic_bspline(gx[0]), by = quadratic_bspline(gx[1]),
                           bz = quadratic_bspline(gx[2]);
        Mat3<T> Cp;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) Cp(a, b) = C(pi, a, b);
        const T m = mass(pi);
        T state[kStateArray<Model>] = {};
        for (int k = 0; k < Model::state_slots; ++k) state[k] = plastic(pi, k);
        Mat3<T> tau;
        // Both branches are captured above, outside the if constexpr (nvcc's extended lambdas).
        const auto& Fv = F;
        const auto& Jv = J;
        const int jb = j_begin;
        const auto& mpv = mp;
        (void)Jv;
        (void)jb;
        if constexpr (kStoresF<Model>) {
          Mat3<T> Fp;
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) Fp(a, b) = Fv(pi, a, b);
          tau = Model::kirchhoff(mpv, Fp, state);
          if constexpr (Model::viscous) {  // Kelvin-Voigt: J eta (C + C^T)
            const T je = det(Fp) * mpv.eta;
            for (int a = 0; a < 3; ++a)
              for (int b = 0; b < 3; ++b) tau(a, b) += je * (Cp(a, b) + Cp(b, a));
          }
        } else {
          (void)Fv;
          tau = Model::kirchhoff(mpv, Jv(pi - jb), Cp, state);
        }
        const Mat3<T> affine = (-dt * vol0(pi) * T(4) * g.inv_dx * g.inv_dx) * tau + m * Cp;
        const T mv[3] = {m * v(pi, 0), m * v(pi, 1), m * v(pi, 2)};
        // The affine term is separable: affine (x_i - x_p) = sum over axes c of affine(:, c) times
        // (index_c - f_c) dx, so each node adds three precomputed vectors instead of a 3x3 product.
        T ax[3][3], ay[3][3], az[3][3];
        for (int i = 0; i < 3; ++i)
          for (int a = 0; a < 3; ++a) {
            ax[i][a] = affine(a, 0) * ((T(i) - bx.fx) * g.dx);
            ay[i][a] = affine(a, 1) * ((T(i) - by.fx) * g.dx);
            az[i][a] = affine(a, 2) * ((T(i) - bz.fx) * g.dx);
          }
        auto acc = grid.access();
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) {
            const T wij = bx.w[i] * by.w[j];
            const T base[3] = {mv[0] + ax[i][0] + ay[j][0], mv[1] + ax[i][1] + ay[j][1], mv[2] + ax[i][2] + ay[j][2]};
            const int row = g.flat(bx.base + i, by.base + j, bz.base);  // nodes row, row + 1, row + 2 along z
            for (int k = 0; k < 3; ++k) {
              const T w = wij * bz.w[k];
              acc(row + k, 0) += w * m;
              for (int a = 0; a < 3; ++a) acc(row + k, a + 1) += w * (base[a] + az[k][a]);
            }
          }
      });
}

}  // namespace splatsim::mpm
