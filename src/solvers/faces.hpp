#pragma once
// Narrow device-side faces through which couplers see solvers (never a cast to a solver type).
// A solver that has a kind of state returns its face from Solver::grid_face / particle_face /
// body_face; the face's Views are the solver's own (no copies), valid between the stages of
// the substep the coupler runs in.
#include <functional>
#include <string>
#include <vector>

#include "backends/exec_space.hpp"
#include "kernels/coupling/body_state.hpp"
#include "kernels/geometry/sdf_sampler.hpp"
#include "kernels/mpm/state.hpp"
#include "solvers/step_context.hpp"

namespace splatsim {

// MPM background grid. In CouplingSlot::AfterPredict the nodes hold (mass, velocity) after the
// grid forces, walls and static colliders; a coupler may change node velocities (the solver's
// finish stage transfers them back to the particles).
struct GridFace {
  mpm::GridNodes<Real, Device> nodes;  // (mass kg, velocity m/s x3) per node
  mpm::GridGeom<Real> geom;            // origin, dx, node counts, domain box
  // Broad phase, refreshed every predict: the bounding box of the particles at the substep's
  // start (m; lo > hi when there are none). Nodes with mass lie within it grown by 2 dx.
  Real lo[3] = {1, 1, 1}, hi[3] = {-1, -1, -1};
  int readers = 0;  // couplers using the face (each adds one); with none, the box is not refreshed
};

// A scene object's particles in a ParticleFace: [begin, end).
struct ParticleRange {
  std::string name;
  int begin = 0, end = 0;
};

class BodyFace;

// Particles of a particle solver (SPH, XPBD): positions, velocities, masses, radii.
struct ParticleFace {
  std::vector<ParticleRange> objects;  // the solver's objects (name order), for couplers that name one
  Kokkos::View<Real* [3], Device> x;  // m
  Kokkos::View<Real* [3], Device> v;  // m/s
  Kokkos::View<Real*, Device> mass;   // kg
  Kokkos::View<Real*, Device> inv_mass;  // 1/kg; 0: a kinematic (pinned) particle, which a coupler must not move
  Kokkos::View<Real*, Device> radius; // m
  // Broad phase, refreshed every predict: the particles' bounding box at the substep's start
  // (m; lo > hi when there are none), their largest speed then (m/s) and largest radius (m).
  // A coupler grows the box by max_speed * dt + max_radius for the substep's reach.
  Real lo[3] = {1, 1, 1}, hi[3] = {-1, -1, -1};
  Real max_speed = 0, max_radius = 0;
  int readers = 0;  // couplers using the face (each adds one); with none, the box is not refreshed
  // Moving boundaries: a coupler joining these particles to rigid bodies (sdf_impulse_sph) points
  // this at the bodies' face in its constructor. SPH then treats every body shape like a static
  // collider in its density and pressure, moving with its link, and adds the reaction of that
  // boundary pressure to the face's impulse accumulator (kernels/sph/moving_boundary.hpp).
  BodyFace* moving_boundaries = nullptr;
  // Inner substeps: a solver that runs substeps of its own inside `project` (XPBD) calls each of
  // these in every iteration of every one of them, after its constraint sweeps and before its
  // walls and static colliders (which keep the last word), with (the World substep's context,
  // substep length h in s, substep index from 0, iteration index from 0); its velocity update
  // v = dx / h follows. Couplers that act on positions at that rate (position_projection) add one.
  std::vector<std::function<void(const StepContext&, double, int, int)>> inner;
  Kokkos::View<Real* [3], Device> x_prev;  // with `inner`: the positions at the inner substep's start, m
};

using BodyLinkState = coupling::BodyLinkState<Real>;

// A collision shape of a link, its SDF placed in the world at the substep's start.
struct BodyShape {
  int link = -1;  // index into BodyFace::links (-1: fixed in the world)
  geometry::SdfSampler<Real, Device> sdf;  // world frame, negative inside; baked grids live on the device
  Real lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // world bounding box of the solid, m
  double friction = -1;  // Coulomb coefficient of the shape; < 0: the coupler's default
  std::string name;      // "<object>/<link>" for messages and counters
};

// All rigid bodies of a solver. The twists are the bodies' velocities at the END of the substep
// as the rigid solver alone would reach them (gravity, PD, joint limits and rigid contacts
// included: a trial step), so a node pressed against a body resting on the ground is stopped,
// and a falling body meets nodes that fall with it. Couplers add impulses [linear (N s); angular about the link
// origin (N m s)] to `impulse` in 64-bit fixed point (integer sums do not depend on the order
// of the threads, so results are bit-identical for any thread count); the rigid solver's finish
// stage applies them as a wrench over the substep and zeroes the accumulator.
class BodyFace {
 public:
  std::vector<BodyShape> shapes;                       // refreshed every predict
  std::vector<std::string> link_names;                 // per link, "<object>/<link>" (RigidSolver::link_index)
  Kokkos::View<BodyLinkState*, Device> links;          // refreshed every predict
  Kokkos::View<long long* [6], Device> impulse;        // fixed point, per link
  double linear_quantum = 0;   // N s per fixed-point unit (a power of two)
  double angular_quantum = 0;  // N m s per fixed-point unit (a power of two)
  int readers = 0;  // couplers using the face (each adds one); with none, no trial step is taken
};

}  // namespace splatsim
