#pragma once
// MLS-MPM state as plain aggregates of Views; the driver (src/solvers/mpm) owns them.
#include "kernels/math/small_matrix.hpp"
#include "kernels/mpm/materials/material.hpp"

namespace splatsim::mpm {

template <class T, class Device>
struct Particles {
  Kokkos::View<T* [3], Device> x;        // position, m
  Kokkos::View<T* [3], Device> v;        // velocity, m/s
  // Kinematic state, only what each material needs (materials with stores_F come first):
  // F for particles [0, F.extent(0)), J for the rest, particle pi at row pi - j_begin.
  Kokkos::View<T* [3][3], Device> F;     // elastic deformation gradient, -
  Kokkos::View<T*, Device> J;            // volume ratio det F of the F-less materials (fluids), -
  int j_begin = 0;                       // index of the first particle with a J row
  Kokkos::View<T* [3][3], Device> C;     // APIC affine velocity (grad v), 1/s
  Kokkos::View<T*, Device> mass;         // kg
  Kokkos::View<T*, Device> vol0;         // rest volume V0, m^3
  // Per-particle plastic state of the materials that have one (kernels/mpm/materials/): as many
  // columns as the most any material present needs, zero columns (nothing allocated) when none.
  Kokkos::View<T**, Device> plastic;
  Kokkos::View<int*, Device> object;     // index of the scene object the particle belongs to
  int size() const { return static_cast<int>(x.extent(0)); }
};

// A node holds (mass, momentum) after P2G and (mass, velocity) after the grid update.
template <class T, class Device>
using GridNodes = Kokkos::View<T* [4], Kokkos::LayoutRight, Device>;

enum WallType : int { kWallSticky = 0, kWallSlip = 1, kWallFriction = 2 };

// Grid geometry and wall parameters: copied by value into kernels.
template <class T>
struct GridGeom {
  T origin[3];   // position of node (0,0,0), m
  T dx;          // cell size, m
  T inv_dx;
  int n[3];      // nodes per axis
  T lo[3];       // domain box: walls sit here and particles are clamped into it, m
  T hi[3];
  int wall;      // WallType for all six walls
  T friction;    // Coulomb coefficient for kWallFriction
  KOKKOS_INLINE_FUNCTION int flat(int i, int j, int k) const { return (i * n[1] + j) * n[2] + k; }
  int nodes() const { return n[0] * n[1] * n[2]; }
};

}  // namespace splatsim::mpm
