#pragma once
// Signed distance field of a voxel occupancy (bodies made of filled splats, whose surface is
// known only as the set of inside cells): exact Euclidean distance transforms (Felzenszwalb and
// Huttenlocher 2012, separable, O(cells)) from the inside and from the outside cells, sampled at
// the cell centres. A node outside gets +(distance to the nearest inside centre - dx / 2), a node
// inside -(distance to the nearest outside centre - dx / 2): zero half-way between the centres
// of an inside and an outside cell, where the voxel surface is.
#include <array>
#include <cstdint>
#include <vector>

namespace splatsim {

// `inside` holds n[0] * n[1] * n[2] flags, index (i * n[1] + j) * n[2] + k; dx the cell size (m).
// Returns the field at the same cells (same index), in m. With no inside (or no outside) cell
// the field is +/- a large value everywhere.
std::vector<float> occupancy_sdf(const std::vector<std::uint8_t>& inside, const std::array<int, 3>& n, double dx);

}  // namespace splatsim
