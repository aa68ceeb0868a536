#pragma once
// SPH particle state on the device. Particles are kept sorted in cell order (re-sorted every
// substep by the solver), so a cell's members are a contiguous index range and the neighbour
// lists point at nearby memory.
#include "backends/kokkos_compat.hpp"
#include "kernels/spatial/cell_list.hpp"

namespace splatsim::sph {

// A wall mirrors the particle's pressure (p_b = p_i): its pressure term is p_i/rho_i^2 + p_b/rho_b^2
// = 2 p_i/rho_i^2 (Akinci et al. 2012 with pressure mirroring).
constexpr double kMirror = 2.0;

template <class T, class Device>
struct Particles {
  Kokkos::View<T* [3], Device> x;    // m
  Kokkos::View<T* [3], Device> v;    // m/s
  Kokkos::View<T* [3], Device> a;    // scratch: accelerations / velocity changes
  Kokkos::View<T*, Device> mass;     // kg
  Kokkos::View<T*, Device> rho0;     // rest density, kg/m^3
  Kokkos::View<int*, Device> object; // index of the particle's object
  Kokkos::View<int*, Device> original;  // construction index (the export order)
  Kokkos::View<T*, Device> rho;      // density of this substep, kg/m^3
  Kokkos::View<T*, Device> alpha;    // DFSPH factor 1 / D_i, (m^8 / kg^2)
  Kokkos::View<T*, Device> pi;       // pressure solve: p / rho^2 summed over the substep (warm start), m^5/(kg s^2)
  Kokkos::View<T*, Device> pi_v;     // divergence solve, the same kind of value (warm start)
  Kokkos::View<T*, Device> err;      // scratch: density error or density rate per particle
  Kokkos::View<T*, Device> psi;      // boundary volume fraction Psi (dimensionless)
  Kokkos::View<T* [3], Device> gpsi; // its gradient, 1/m
  Kokkos::View<T*, Device> vpsi;     // moving boundaries' sum_k v_b,k . grad Psi_k, 1/s (empty without any)
  Kokkos::View<int*, Device> nbr_count;   // fluid neighbours within h (self excluded)
  Kokkos::View<int**, Kokkos::LayoutRight, Device> nbr;  // their indices, nbr_count(i) of each row
  // Per neighbour of this substep: m_j grad W(x_i - x_j) / (x_i - x_j), kg/m^5 (filled with the
  // density, so the solves' sweeps take no square root, kernel branch or mass load per pair).
  Kokkos::View<T**, Kokkos::LayoutRight, Device> gw;
  int size() const { return static_cast<int>(x.extent(0)); }
};

// Per object (index Particles::object): viscosity parameters.
template <class T, class Device>
struct ObjectParams {
  Kokkos::View<T*, Device> mu;    // dynamic viscosity (Morris et al. 1997), Pa s
  Kokkos::View<T*, Device> xsph;  // XSPH factor epsilon (dimensionless)
};

}  // namespace splatsim::sph
