#pragma once
// Contacts for articulated rigid bodies (SPEC §5.1, issue 5): collision shapes on links
// (sphere, box) against a ground plane z = 0 and against each other; contact points and
// normals; Projected Gauss-Seidel on velocities in generalised coordinates with a Coulomb
// friction cone (per-contact disc clamp |lambda_t| <= mu lambda_n), restitution, and
// Baumgarte or split-impulse position correction.
//
// Contact convention: a contact acts between link_a and link_b (-1 = world / ground); the
// normal points from b to a; depth > 0 is penetration, depth < 0 a gap within the margin
// (speculative contact: the solver lets the gap close in one step, no more).
// Per contact, rows J (1 x nv) for the normal and two tangents: J = d . (Jp_a(p) - Jp_b(p)),
// Jp the point Jacobian from the links' motion subspaces. PGS uses W_ii = J_i M^-1 J_i^T with
// M^-1 J_i^T from the (sparse LTDL or dense LDL^T) factorisation of M.
// Step (ContactStepper::step): v* = v + dt M^-1 f(q, v) (semi-implicit Euler forward
// dynamics, integrator.hpp); PGS impulses on v*; (split impulse: a second PGS on a
// pseudo-velocity that removes penetration beyond `slop` and is not kept); q' = q (+) dt v'.
// Contacts are warm-started from the last step's impulses (same link pair, point within
// warm_match in link_a's frame); contacts within `margin` of touching are speculative.
// Box-box uses the six face axes of SAT (no edge-edge axes yet): the incident face clipped
// (Sutherland-Hodgman) against the reference face's side planes. Pairs on the same link are
// skipped; parent/child pairs are not (give them no overlapping shapes, or self_collision off).
#include <vector>

#include "rigid/dynamics.hpp"
#include "rigid/integrator.hpp"

namespace splatsim::rigid {

enum class ShapeType : int { Sphere = 0, Box = 1 };

// A collision shape attached to a link, posed in the link frame.
struct CollisionShape {
  ShapeType type = ShapeType::Box;
  int link = 0;
  V3 pos{{0, 0, 0}};
  double quat[4] = {1, 0, 0, 0};  // w x y z
  V3 size{{0.1, 0.1, 0.1}};       // box: half extents; sphere: size[0] = radius
  double friction = -1;           // < 0: ContactParams::friction
};

enum class PositionCorrection : int { None = 0, Baumgarte = 1, SplitImpulse = 2 };

struct ContactParams {
  int iterations = 50;        // PGS sweeps (upper bound)
  double tolerance = 1e-10;   // stop when the largest impulse change in a sweep is below this
  double friction = 0.5;      // Coulomb mu (default for shapes with friction < 0)
  double restitution = 0;     // normal restitution coefficient
  double restitution_threshold = 0.2;  // m/s: no bounce for slower approach
  double margin = 0.005;      // m: contacts are generated for gaps below this
  PositionCorrection correction = PositionCorrection::SplitImpulse;
  double erp = 0.2;           // fraction of (depth - slop) removed per step
  double slop = 1e-4;         // m: penetration left alone
  bool ground = true;         // plane z = 0
  bool self_collision = true; // shape-shape between different links
  double warm_start = 1.0;    // fraction of last step's impulses a matching contact starts from
  double warm_match = 2e-3;   // m: same link pair and contact point (link_a frame) within this
};

struct Contact {
  int link_a = -1, link_b = -1;
  V3 point{{0, 0, 0}}, normal{{0, 0, 1}};
  double depth = 0, friction = 0.5;
  double impulse[3] = {0, 0, 0};  // normal, tangent 1, tangent 2 (after the solve)
};

// Contacts at the link poses `st` (forward_kinematics). Appends to `out` (cleared first).
void find_contacts(const ArticulationModel& m, const std::vector<CollisionShape>& shapes,
                   const std::vector<LinkState>& st, const ContactParams& p, std::vector<Contact>& out);

// World-frame point Jacobian (3 x nv, row-major) of the point p (world) fixed to link i.
void point_jacobian(const ArticulationModel& m, const std::vector<LinkState>& st, int link, const V3& p,
                    double* Jp);

// Box inertia about its centre (half extents h) and a free-floating box link.
M3 box_inertia(double mass, const V3& half);
Link free_box_link(double mass, const V3& half);

class ContactStepper {
 public:
  ContactStepper(const ArticulationModel& m, std::vector<CollisionShape> shapes, ContactParams p = {});

  ContactParams params;
  double dt;                          // model timestep by default
  bool dense = false;                 // dense LDL^T instead of the sparse LTDL
  std::vector<double> tau, fext;      // nv, 6 nlinks (integrator.hpp's conventions)
  std::vector<CollisionShape> shapes;

  // One step; throws InputError on wrong sizes; false if M was not positive definite.
  bool step(std::vector<double>& qpos, std::vector<double>& qvel);
  const std::vector<Contact>& contacts() const { return contacts_; }
  int last_iterations() const { return iterations_; }

 private:
  // PGS on v over the rows; target b per row; returns sweeps used. normal_only: skip friction.
  // lambda: initial impulses (already applied to v), updated in place.
  int pgs(double* v, const std::vector<double>& b, bool friction, std::vector<double>& lambda);
  ArticulationModel model_;
  std::vector<int> dof_parent_;
  std::vector<LinkState> st_;
  std::vector<double> buf_;
  std::vector<Contact> contacts_, previous_;
  std::vector<V3> local_, previous_local_;  // contact points in link_a's frame (warm start)
  std::vector<double> J_, MJ_, W_;  // rows x nv, rows x nv, rows
  int iterations_ = 0;
};

}  // namespace splatsim::rigid
