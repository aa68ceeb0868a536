#pragma once
// Narrow-phase contact generation for rigid shapes (SPEC §5.1): shape pairs, shapes on the
// ground plane z = 0, and shapes against SDFs (mesh shapes, static colliders).
// Convention (as rigid/contacts.hpp): the normal points from b to a, depth > 0 is penetration,
// depth < 0 a gap within the margin; the point lies midway between the two surfaces.
//
// Exact pairs: sphere-sphere, sphere-box, sphere-capsule (closest point on the segment),
// capsule-capsule (segment-segment closest points; nearly parallel capsules, |sin| < 0.05, get
// a contact at each end of their overlap instead), sphere-cylinder (the cylinder's exact
// distance at the sphere centre), box-box (SAT on the six face axes, incident face clipped
// against the reference face: no edge-edge axes), ground against sphere, box (corners),
// capsule (end spheres) and cylinder (four rim points of each cap: the lowest one and those at
// 90, 180 and 270 degrees from it, so a cylinder rests on its face or its side).
// Capsule-box: sphere-box at both ends and at the segment point closest to the box (golden
// section on the convex distance); a capsule crossing a box edge gets the one contact there.
// Approximations (feature points of one shape against the exact SDF of the other, both ways,
// at most 8 contacts per direction kept by farthest-point selection from the deepest): cylinder
// against box, capsule and cylinder; every pair with a mesh; every shape against a static SDF.
// Feature points: sphere centre (radius r); capsule segment samples (radius r, spacing <= r);
// box corners, edge midpoints and face centres; cylinder rim points (8 per cap), cap centres,
// and axis samples of radius r between the caps; mesh vertices. They miss edge-edge crossings
// between two cylinders or a cylinder and a box edge, and a mesh's sharp features are only
// seen through its vertices.
#include <vector>

#include "rigid/contact_sdf.hpp"
#include "rigid/model.hpp"

namespace splatsim::rigid {

struct Contact {
  int link_a = -1, link_b = -1;
  V3 point{{0, 0, 0}}, normal{{0, 0, 1}};
  double depth = 0, friction = 0.5;
  double impulse[3] = {0, 0, 0};  // normal, tangent 1, tangent 2 (after the solve)
};

// A shape at its world pose. `sdf` (mesh shapes) is placed at (R, c).
struct WorldShape {
  const CollisionShape* s = nullptr;
  const ShapeMesh* mesh = nullptr;
  HostSdf sdf;
  V3 c{{0, 0, 0}};
  M3 R{};
  double bound = 0;  // bounding-sphere radius about c
};

// Bounding-sphere radius of a shape about its origin.
double shape_bound(const CollisionShape& s, const ShapeMesh* mesh);

// Contacts between A and B (normal from B to A), friction mu; appends to out.
void collide_shapes(const WorldShape& A, const WorldShape& B, double margin, double mu, std::vector<Contact>& out);
// A against the ground plane z = 0 (link_b = -1).
void collide_ground(const WorldShape& A, double margin, double mu, std::vector<Contact>& out);
// A against a static SDF (link_b = -1).
void collide_static(const WorldShape& A, const HostSdf& sdf, double margin, double mu, std::vector<Contact>& out);

}  // namespace splatsim::rigid
