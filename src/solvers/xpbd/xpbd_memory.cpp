// The XPBD solver's memory estimate (SolverInfo::memory): what XpbdSolver allocates, counted as
// device_bytes() counts it, from each object's resolution (a cloth mesh: its vertices and faces),
// without building the model.
#include <algorithm>
#include <cmath>

#include "common/bytes.hpp"
#include "kernels/xpbd/dihedral_bending.hpp"
#include "kernels/xpbd/distance.hpp"
#include "kernels/xpbd/isometric_bending.hpp"
#include "kernels/xpbd/neo_hookean.hpp"
#include "solvers/registry.hpp"
#include "solvers/xpbd/xpbd_keys.hpp"
#include "solvers/xpbd/xpbd_solver.hpp"

namespace splatsim {

namespace {
// A constraint's indices, rest values, and compliance and multiplier per row (XpbdSolver).
template <class C>
double constraint_bytes(int rows = 1) {
  return C::arity * double(sizeof(int)) + (C::num_params + 2 * rows) * double(sizeof(Real));
}
}  // namespace

MemoryEstimate xpbd_memory_estimate(const Scene& scene, const Assets& assets, const std::vector<int>& objects) {
  const double R = sizeof(Real), I = sizeof(int);
  const double distance = constraint_bytes<xpbd::Distance>(), dihedral = constraint_bytes<xpbd::DihedralBending>(),
               isometric = constraint_bytes<xpbd::IsometricBending>();
  const double tet = constraint_bytes<xpbd::NeoHookean>(2), triangle = 3 * I;
  double particles = 0, bytes = 0;
  bool self = false, fluid = false;
  for (int id : objects) {
    const ObjectSpec& o = scene.objects[static_cast<std::size_t>(id)];
    const XpbdObjectSpec& x = xpbd_spec(o);
    const double nx = x.resolution[0], ny = x.resolution[1], nz = x.resolution[2];
    double n = nx * ny * nz;
    if (x.kind == "cloth") {
      double edges = 0, inner = 0, faces = 0;  // a grid's, or a mesh's (3 half-edges per face)
      if (x.grid) {
        const double a = std::max({nx, ny, nz}), b = nx * ny * nz / a;  // the two in-plane counts
        faces = 2 * (a - 1) * (b - 1);
        edges = a * (b - 1) + b * (a - 1) + (a - 1) * (b - 1);
        inner = edges - 2 * (a - 1) - 2 * (b - 1);
      } else if (const auto& mesh = assets.object_meshes[static_cast<std::size_t>(id)]) {
        n = double(mesh->mesh.vertices.size());
        faces = double(mesh->mesh.faces.size());
        edges = inner = 1.5 * faces;
      }
      bytes += edges * distance + inner * (x.isometric_bending ? isometric : dihedral) + faces * triangle;
      self = self || x.self_collision;
    } else if (x.kind == "soft_body") {  // six tets per lattice cell, two triangles per boundary face
      bytes += 6 * (nx - 1) * (ny - 1) * (nz - 1) * tet +
               4 * ((nx - 1) * (ny - 1) + (ny - 1) * (nz - 1) + (nx - 1) * (nz - 1)) * triangle;
    } else {
      fluid = true;
    }
    particles += n;
  }
  // Per particle: the state (11 reals); with self-collision its flag, rest and snapshot positions
  // and cell list entries; with a fluid its flag, density, multiplier, velocity snapshot and
  // neighbour list (its initial slots and count).
  double per_particle = 11 * R;
  if (self || fluid) per_particle += 3 * R + 2 * I;
  if (self) per_particle += 3 * R + I;
  if (fluid) per_particle += 5 * R + (2 + XpbdSolver::kPbfInitialNeighbours) * I;
  bytes += particles * per_particle;
  MemoryEstimate e;
  e.bytes = static_cast<std::size_t>(std::min(bytes, 1.8e19));
  e.detail = "~" + format_count(particles) + " particles with their constraints " + format_bytes(bytes);
  return e;
}

}  // namespace splatsim
