#pragma once
// Host helpers every coupler that pushes rigid bodies shares (couplers/body_impulses.cpp): the
// fixed-point impulse totals of a body face, the speed of a body shape's surface, and the
// bookkeeping of the impulse a substep gave the bodies.
#include <vector>

#include "solvers/faces.hpp"

namespace splatsim {

// Sum over links of the accumulator's linear part, in fixed-point units (exact).
std::vector<long long> linear_totals(const BodyFace& face);

// Largest speed of a point of the shape's box: |v| + |w| R about the link origin, m/s.
double shape_speed(const BodyShape& s, const BodyLinkState& b);
// The largest shape_speed over the face's shapes on links (fixed shapes do not move), m/s.
double max_shape_speed(const BodyFace& face);

// Adds the linear impulse between two linear_totals to total (N s) and returns its magnitude.
double add_impulse(const BodyFace& face, const std::vector<long long>& before, const std::vector<long long>& after,
                   double total[3]);

}  // namespace splatsim
