#pragma once
// Joint limits as one-sided constraint rows for the contact solver (SPEC §5.1): a limited
// hinge or slide dof gets a row at each bound it is near, J = +e_dof (lower) or -e_dof (upper),
// gap = q - lo or hi - q; a limited ball joint (range[1] = largest rotation angle, a cone about
// every axis) gets J = -axis over its three dofs, gap = range[1] - angle, with axis/angle those
// of its quaternion (d angle / dt = axis . omega). The solver keeps J v >= -gap / dt
// (speculative: the joint may reach the bound within the step, not pass it), impulse >= 0.
// A row is active when the gap, or the gap predicted after the step at the current velocity,
// is below `margin`.
#include <vector>

#include "rigid/model.hpp"

namespace splatsim::rigid {

struct JointLimit {
  int link = 0;
  int dof = 0;         // first dof of the row
  int ndof = 1;        // 1 (hinge, slide) or 3 (ball)
  double J[3] = {0, 0, 0};  // row entries on dofs dof .. dof + ndof - 1
  double gap = 0;      // rad or m to the bound; < 0: past it
  int side = 0;        // 0 lower, 1 upper (ball: 1)
  double impulse = 0;  // after the solve
};

// Active limit rows at (qpos, qvel) for a step of dt; appends to out (cleared first).
void find_limits(const ArticulationModel& m, const double* qpos, const double* qvel, double dt, double margin,
                 std::vector<JointLimit>& out);

}  // namespace splatsim::rigid
