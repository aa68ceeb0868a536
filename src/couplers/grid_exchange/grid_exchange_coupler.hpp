#pragma once
// MPM <-> particle solver (SPH, XPBD) two-way coupling by grid-mediated momentum exchange (SPEC
// section 6, item 3; device code in kernels/coupling/grid_exchange.hpp). Each MPM node with mass
// and the external particles within its B-spline support take a common velocity (perfectly
// inelastic within the substep); the node's momentum change goes back to those particles split
// by mass and weight. Registered twice, mpm <-> sph and mpm <-> xpbd, with the slot at which the
// exchanged velocities become both sides' position update (grid_exchange_coupler.cpp).
#include <nlohmann/json.hpp>

#include "couplers/coupler.hpp"
#include "kernels/coupling/grid_exchange.hpp"
#include "scene/keys.hpp"
#include "scene/scene.hpp"
#include "solvers/faces.hpp"

namespace splatsim {

struct GridExchangeSettings {
  double strength = 1;  // fraction of the way to the common velocity per substep, in [0, 1]
  double separation = 0.5;  // beta: fraction of an overlap with MPM material removed per substep, in [0, 1]
  bool slip = false;        // exchange only the velocity along the MPM material's normal (tangential slip)
  bool pic = true;      // particles move towards the common velocity ("pic"), or split the node's change by mass ("flip")
};

class GridExchangeCoupler final : public Coupler {
 public:
  GridExchangeCoupler(const GridExchangeSettings& settings, GridFace& grid, ParticleFace& particles, std::string pair);
  void couple(const StepContext& ctx) override;
  double stable_dt(double cfl) const override;
  nlohmann::json counters() const override;
  void checkpoint(Checkpoint& c) override;  // counters and the last broad phase (stable_dt reads it)

  long long launches() const { return launches_; }  // substeps whose boxes overlapped
  long long skipped() const { return skipped_; }    // substeps the broad phase skipped
  long long node_exchanges() const { return node_exchanges_; }
  // Momentum given to the MPM nodes since the start (the particles got its negative), N s.
  const double* momentum_to_mpm() const { return to_mpm_; }

 private:
  GridFace& grid_;
  ParticleFace& particles_;
  std::string pair_;
  Real strength_;
  int pic_, slip_;
  Real separation_;
  long long pushes_ = 0;
  bool near_ = true;  // the boxes overlapped in the last substep (or none ran yet)
  long long substeps_ = 0, launches_ = 0, skipped_ = 0, node_exchanges_ = 0;
  double to_mpm_[3] = {0, 0, 0};
  double exchanged_ = 0;  // sum over substeps of |momentum to the MPM nodes|, N s
  Kokkos::View<int* [3], Device> base_;
  Kokkos::View<Real* [3][3], Device> w_, dw_;
  Kokkos::View<Real* [4], Device> J_;
  Kokkos::View<int*, Device> sel_;
  Kokkos::View<Real* [3], Device> key_;
  Kokkos::View<Real* [7], Device> u_;
  Kokkos::View<Real* [3], Device> dp_, nrm_;
  spatial::CellList<Device> cells_;
};

// [coupling.grid_exchange] (defaults when the scene has none); grid_exchange_keys.cpp.
GridExchangeSettings grid_exchange_settings(const Scene& scene);
void register_grid_exchange_keys(KeyRegistry& keys);

}  // namespace splatsim
