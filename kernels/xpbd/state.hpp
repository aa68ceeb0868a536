#pragma once
// XPBD state on the device (SPEC 5.3): the particles, and per constraint type its constraints
// stored by colour (constraints of one colour share no particle, so a colour is projected in
// parallel without races: Gauss-Seidel within a colour, colours one after the other).
#include "backends/kokkos_compat.hpp"
#include "kernels/math/small_matrix.hpp"

namespace splatsim::xpbd {

template <class T, class Device>
struct Particles {
  Kokkos::View<T* [3], Device> x;       // m, current (predicted, then projected) positions
  Kokkos::View<T* [3], Device> x_prev;  // m, positions at the start of the substep
  Kokkos::View<T* [3], Device> v;       // m/s
  Kokkos::View<T*, Device> w;           // inverse mass, 1/kg (0: pinned, kinematic)
  Kokkos::View<T*, Device> radius;      // m, distance kept from walls and colliders (the object's thickness)
  int size() const { return static_cast<int>(x.extent(0)); }
};

// The constraints of one type C (C::arity particles, C::num_params rest values, C::rows scalar rows each).
template <class C, class T, class Device>
struct ConstraintSet {
  Kokkos::View<int* [C::arity], Device> idx;        // particle indices
  Kokkos::View<T* [C::num_params], Device> params;  // rest values (C's units)
  Kokkos::View<T* [C::rows], Device> compliance;    // alpha per row, C's units^2 / J
  Kokkos::View<T* [C::rows], Device> lambda;        // Lagrange multipliers, accumulated over a substep
  int size() const { return static_cast<int>(idx.extent(0)); }
};

template <class T, class XV>
KOKKOS_INLINE_FUNCTION Vec3<T> load3(const XV& x, int i) {
  return vec3<T>(x(i, 0), x(i, 1), x(i, 2));
}

}  // namespace splatsim::xpbd
