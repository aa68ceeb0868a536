#pragma once
// Contacts for articulated rigid bodies (SPEC §5.1, issue 5): collision shapes on links
// against a ground plane z = 0, each other and static colliders; contact points and
// normals; Projected Gauss-Seidel on velocities in generalised coordinates with a Coulomb
// friction cone (per-contact disc clamp |lambda_t| <= mu lambda_n), restitution, and
// Baumgarte or split-impulse position correction.
//
// Contact convention: a contact acts between link_a and link_b (-1 = world / ground); the
// normal points from b to a; depth > 0 is penetration, depth < 0 a gap within the margin
// (speculative contact: the solver lets the gap close in one step, no more).
// Per contact, rows J (1 x nv) for the normal and two tangents: J = d . (Jp_a(p) - Jp_b(p)),
// Jp the point Jacobian from the links' motion subspaces. With M = L^T D L (sparse LTDL on the
// dof tree) each row keeps Y_i = L^-T J_i^T, non-zero only on the dofs of its links' chains to
// the root (dense LDL^T: Y_i = L^-1 J_i^T, dense); J_i M^-1 J_j^T = Y_i . D^-1 Y_j. PGS keeps
// u = sum_j Y_j lambda_j, so a row's velocity J_i v = J_i v* + Y_i . D^-1 u and its update of u
// cost twice its non-zeros, not nv; a contact's three rows share theirs and are done in one
// pass; v = v* + L^-1 D^-1 u once at the end.
// Step (ContactStepper::step): v* = v + dt M^-1 f(q, v) (semi-implicit Euler forward
// dynamics, integrator.hpp); PGS impulses on v*; (split impulse: a second PGS on a
// pseudo-velocity that removes penetration beyond `slop` and is not kept); q' = q (+) dt v'.
// Contacts are warm-started from the last step's impulses (same link pair, point within
// warm_match in link_a's frame); contacts within `margin` of touching, plus the distance the
// shapes can travel in the step (link speeds at the start of the step), are speculative.
// Shapes (model.hpp: sphere, box, capsule, cylinder, mesh; rigid/contact_geometry.hpp says
// which pairs are exact and which approximated) collide with the ground plane, each other and
// static SDF colliders (contact_sdf.hpp). Pair filters, MuJoCo's: shapes on the same weld body
// (bodies joined without joints) never collide, nor a body with its parent unless
// ContactParams::filter_parent is false (the world, body 0, is nobody's parent for this rule),
// nor body pairs in ArticulationModel::contact_excludes, nor pairs whose contype/conaffinity
// bitmasks do not meet. Pair friction is the larger of the two shapes' (MuJoCo's rule);
// ContactParams::friction where neither gives one.
// Joint limits (contact_limits.hpp) are one-sided rows solved in the same PGS, with the
// same speculative treatment and position correction as the contact normals.
#include <array>
#include <vector>

#include "kernels/rigid/position_correction.hpp"
#include "rigid/contact_geometry.hpp"
#include "rigid/contact_limits.hpp"
#include "rigid/contact_sdf.hpp"
#include "rigid/dynamics.hpp"
#include "rigid/integrator.hpp"

namespace splatsim {
class Checkpoint;  // world/checkpoint.hpp
}

namespace splatsim::rigid {

struct ContactParams {
  int iterations = 50;        // PGS sweeps (upper bound)
  double tolerance = 1e-10;   // stop when the largest impulse change in a sweep is below this,
  double velocity_tolerance = 1e-5;  // or the largest row velocity change (|d lambda| W, m/s or rad/s) is
  double friction = 0.5;      // Coulomb mu (default for shapes with friction < 0)
  double restitution = 0;     // normal restitution coefficient
  double restitution_threshold = 0.2;  // m/s: no bounce for slower approach
  double margin = 0.005;      // m: contacts are generated for gaps below this
  PositionCorrection correction = PositionCorrection::SplitImpulse;
  double erp = 0.2;           // fraction of (depth - slop) removed per step
  double slop = 1e-4;         // m: penetration left alone
  bool ground = true;         // plane z = 0
  bool self_collision = true; // shape-shape between different links of one articulation (CollisionShape::group)
  bool filter_parent = true;  // skip parent-child body pairs (MuJoCo's default)
  // Also skip a robot's world-fixed shapes (a URDF base welded to the world) against its links
  // attached to the world by a hinge or slide, shapes of the same group only. Off by default:
  // MuJoCo never applies the parent rule to the world.
  bool filter_base = false;
  bool limits = true;         // joint limit rows for limited joints
  double limit_margin = 0.01; // rad or m: limit rows within this of a bound (or reaching it this step)
  double warm_start = 1.0;    // fraction of last step's impulses a matching contact starts from
  double warm_match = 2e-3;   // m: same link pair and contact point (link_a frame) within this
};

// Shape index pairs (i < j) that pass the filters above (not the distance test).
std::vector<std::array<int, 2>> collision_pairs(const ArticulationModel& m, const std::vector<CollisionShape>& shapes,
                                                const ContactParams& p);

// Contacts at the link poses `st` (forward_kinematics), into `out` (cleared first); link_a is
// never -1. Mesh shapes need their SDF baked (bake_shape_meshes). InputError on a shape whose
// link or mesh index is out of range.
void find_contacts(const ArticulationModel& m, const std::vector<CollisionShape>& shapes,
                   const std::vector<LinkState>& st, const ContactParams& p, std::vector<Contact>& out,
                   const std::vector<StaticSdf>& statics = {});

// World-frame point Jacobian (3 x nv, row-major) of the point p (world) fixed to link i.
void point_jacobian(const ArticulationModel& m, const std::vector<LinkState>& st, int link, const V3& p,
                    double* Jp);

// Box inertia about its centre (half extents h) and a free-floating box link.
M3 box_inertia(double mass, const V3& half);
Link free_box_link(double mass, const V3& half);

// Seconds spent in each phase of ContactStepper::step, summed over steps (when profiling).
struct StepTiming {
  double dynamics = 0;   // RNEA, CRBA, factorisation, unconstrained velocity
  double collision = 0;  // contact and limit detection
  double rows = 0;       // Jacobian rows, M^-1 J^T, targets, warm start
  double solve = 0;      // PGS (velocity and split impulse)
  double integrate = 0;  // positions
  long steps = 0;
};

class ContactStepper {
 public:
  // Shapes given apart from the model (the model's meshes serve Mesh shapes).
  ContactStepper(const ArticulationModel& m, std::vector<CollisionShape> shapes, ContactParams p = {});
  // The model's own shapes (ArticulationModel::shapes, from the MJCF/URDF loaders); a model
  // ground plane (ArticulationModel::ground) gives the ground's friction and bitmasks.
  explicit ContactStepper(const ArticulationModel& m, ContactParams p = {});

  ContactParams params;
  double dt;                          // model timestep by default
  bool dense = false;                 // dense LDL^T instead of the sparse LTDL
  // SemiImplicitEuler (optionally with implicit joint damping, MuJoCo's Euler) or ImplicitFast
  // (implicit in joint damping, stiffness and PD; the contact rows then use M + dt D + dt^2 K).
  // Other integrators: InputError from step().
  Integrator integrator = Integrator::SemiImplicitEuler;
  bool euler_implicit_damping = false;
  std::vector<double> tau, fext;      // nv, 6 nlinks (integrator.hpp's conventions)
  std::vector<PdController> pd;       // nv (implicit in ImplicitFast, explicit otherwise)
  std::vector<CollisionShape> shapes;
  std::vector<StaticSdf> statics;     // world-fixed SDF colliders
  bool profile = false;               // accumulate timing()

  // One step; throws InputError on wrong sizes; false if M was not positive definite.
  bool step(std::vector<double>& qpos, std::vector<double>& qvel);
  // The warm start the next step reads (last step's contacts, limits and their impulses), for
  // resuming a run (world/checkpoint.hpp; saves or loads). contacts_checkpoint.cpp.
  void checkpoint(splatsim::Checkpoint& c);
  const std::vector<Contact>& contacts() const { return contacts_; }
  const std::vector<JointLimit>& limits() const { return limits_; }
  int last_iterations() const { return iterations_; }
  const StepTiming& timing() const { return timing_; }
  const ArticulationModel& model() const { return model_; }

 private:
  void init();
  void build_rows(const double* vpre, const double* vstar);
  void half_solve(double* x, const std::vector<int>& nz) const;
  void finish_solve(double* x) const;
  // PGS over the rows: J_r v = c_r + Yd_r . u; target b per row; returns sweeps used. friction
  // false: normal and limit rows only. lambda: initial impulses (already in u), updated in place.
  int pgs(const std::vector<double>& c, const std::vector<double>& b, bool friction, std::vector<double>& lambda,
          double* u);
  ArticulationModel model_;
  std::vector<int> dof_parent_;
  std::vector<LinkState> st_;
  std::vector<double> buf_;
  std::vector<Contact> contacts_, previous_;
  std::vector<JointLimit> limits_, previous_limits_;
  std::vector<V3> local_, previous_local_;  // contact points in link_a's frame (warm start)
  // Rows: 3 per contact (normal, two tangents), then one per limit. Each row r keeps
  // Y = half_solve(J_r^T) (sparse: the dofs of its links' chains to the root, rnz_[rbeg_[r] ..
  // rbeg_[r + 1])), Yd = Y / D, W = J_r M^-1 J_r^T = Y . Yd, c = J_r v*.
  std::vector<double> W_, G_, c_, bvel_, bpos_, lam_, zero_, Y_, Yd_;  // G: 2 per contact
  std::vector<int> rnz_, rbeg_;
  std::vector<std::array<int, 2>> pairs_;
  std::size_t pairs_for_ = static_cast<std::size_t>(-1);  // shapes.size() the pairs were made for
  bool pairs_parent_ = true, pairs_self_ = true, pairs_base_ = false;
  std::vector<HostSdf> mesh_sdf_;
  std::vector<double> bounds_, reach_;
  std::vector<WorldShape> ws_;
  std::vector<V3> col3_;   // point Jacobian columns of the row being built
  std::vector<char> mark_;
  int iterations_ = 0;
  StepTiming timing_;
};

}  // namespace splatsim::rigid
