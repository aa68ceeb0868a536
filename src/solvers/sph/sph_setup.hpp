#pragma once
// Host preprocessing of SPH objects: each object's volume filled with particles on a cubic
// lattice of spacing 2 r (boxes start r inside their faces, so a block against a wall starts at
// the distance where the wall's density contribution completes its particles' density), and
// the boundary table of the kernel.
#include <array>
#include <vector>

#include "assets/assets.hpp"
#include "scene/scene.hpp"

namespace splatsim {

struct SphObjectInit {
  int scene_index = 0;
  std::vector<Vec3d> particles;  // m
};

std::vector<SphObjectInit> prepare_sph_objects(const Scene& scene, const Assets& assets, const std::vector<int>& ids);

// Sum over the infinite lattice of spacing 2 r of W(|x_j|), 1/m^3: the mass m = rho0 / this
// gives an interior lattice particle exactly the rest density.
double sph_lattice_kernel_sum(int kernel_kind, double h, double r);

// Psi(d) and A(d) = -dPsi/dd of a plane at distance d, for d = -h + k 2h/(n-1): the kernel's
// integral over the half space beyond the plane, scaled so that a lattice particle at d = r
// from a wall has the rest density (the lattice's missing half replaced by the wall).
std::vector<double> sph_boundary_table(int kernel_kind, double h, double r, int n);

// Where domain walls meet (edges, corners) their volume fractions combine by inclusion-exclusion,
// Psi = sum_a Psi_a - k2 sum_{a<b} Psi_a Psi_b + k3 Psi_x Psi_y Psi_z; k2 and k3 make the lattice
// particle nearest an edge or a corner exact (k = 1 would be the product rule).
std::array<double, 2> sph_wall_overlap(int kernel_kind, double h, double r);

}  // namespace splatsim
