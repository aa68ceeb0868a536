#pragma once
// Shared by the ArticulationBatch kernel tests: the robots directory, the KUKA iiwa model, and
// the tolerance against host references (host backends run the very same instructions, so
// results are identical; a GPU may contract multiply-adds differently: 1e-10).
#include <string>

#include "rigid/urdf_loader.hpp"
#include "support/test_space.hpp"

namespace splatsim::test {

inline const std::string kRobots = std::string(SPLATSIM_SHARED_DIR) + "/data/robots/";

constexpr bool kBatchOnHost =
    Kokkos::SpaceAccessibility<Kokkos::HostSpace, TestExecSpace::memory_space>::accessible;
constexpr double kBatchTol = kBatchOnHost ? 0.0 : 1e-10;

inline const rigid::ArticulationModel& iiwa() {
  static const rigid::ArticulationModel m = rigid::load_urdf(kRobots + "pybullet_kuka_iiwa/model.urdf").model;
  return m;
}

}  // namespace splatsim::test
