#pragma once
// One rigid link as coupling kernels read it (filled by the rigid solver's body face every
// substep): pose and twist at the substep's start, and its mass properties.
#include "kernels/math/small_matrix.hpp"

namespace splatsim::coupling {

template <class T>
struct BodyLinkState {
  T p[3];     // world position of the link frame's origin, m
  T R[3][3];  // link-to-world rotation
  T v[3];     // world velocity of the origin, m/s
  T w[3];     // world angular velocity, rad/s
  T mass;     // kg (0 for a link welded to the world)
  T com[3];   // world position of the centre of mass, m
  int dynamic;  // 1: moves under the couplers' impulses; 0: welded to the world
  // Velocity of the body at world point x: v + w x (x - p).
  KOKKOS_INLINE_FUNCTION void point_velocity(const T x[3], T out[3]) const {
    const T r[3] = {x[0] - p[0], x[1] - p[1], x[2] - p[2]};
    out[0] = v[0] + w[1] * r[2] - w[2] * r[1];
    out[1] = v[1] + w[2] * r[0] - w[0] * r[2];
    out[2] = v[2] + w[0] * r[1] - w[1] * r[0];
  }
};

}  // namespace splatsim::coupling
