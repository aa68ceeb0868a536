#include "couplers/grid_exchange/grid_exchange_coupler.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "couplers/registry.hpp"
#include "kernels/diagnostics/bounding_box.hpp"

namespace splatsim {

namespace {
constexpr double kMomentumQuantum = 9.094947017729282e-13;  // 2^-40 N s, the counters' fixed point
// Reach of a node's or a particle's quadratic B-spline support, in cells (1.5, rounded up to be safe).
constexpr double kSupportCells = 2.0;
// MPM occupancy (node mass over a full node's) kept outside: half a cell beyond the material's surface.
constexpr double kSurfaceOccupancy = 0.2;
}  // namespace

GridExchangeCoupler::GridExchangeCoupler(const GridExchangeSettings& s, GridFace& grid, ParticleFace& particles,
                                         std::string pair)
    : grid_(grid), particles_(particles), pair_(std::move(pair)), strength_(Real(s.strength)), pic_(s.pic ? 1 : 0), slip_(s.slip ? 1 : 0), separation_(Real(s.separation)) {
  ++grid.readers;
  ++particles.readers;
}

void GridExchangeCoupler::couple(const StepContext& ctx) {
  ++substeps_;
  const mpm::GridGeom<Real>& g = grid_.geom;
  const int n = static_cast<int>(particles_.x.extent(0));
  // Broad phase. Both boxes are of the positions the exchange reads (the substep's start: the
  // MPM P2G and the particle solver's positions are not moved before this slot), so they need no
  // growth for motion: nodes with mass lie within the MPM box grown by the support, and a
  // particle reaches nodes within its support.
  const Real reach = Real(kSupportCells) * g.dx;
  coupling::ExchangeBox box;
  bool empty = n == 0 || !boxes_overlap(grid_.lo, grid_.hi, reach, particles_.lo, particles_.hi, reach);
  for (int a = 0; a < 3 && !empty; ++a) {
    const double lo = std::max(double(grid_.lo[a]), double(particles_.lo[a])) - double(reach);
    const double hi = std::min(double(grid_.hi[a]), double(particles_.hi[a])) + double(reach);
    box.lo[a] = int(std::max(0.0, std::ceil((lo - double(g.origin[a])) / double(g.dx))));
    box.hi[a] = int(std::min(double(g.n[a] - 1), std::floor((hi - double(g.origin[a])) / double(g.dx))));
    empty = !(box.lo[a] <= box.hi[a]);
  }
  near_ = !empty;
  if (empty) {
    ++skipped_;
    return;
  }
  ++launches_;
  const ExecSpace& exec = ctx.exec;
  if (static_cast<int>(base_.extent(0)) != n) {
    base_ = decltype(base_)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::grid_exchange::base"), n);
    w_ = decltype(w_)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::grid_exchange::w"), n);
    dw_ = decltype(dw_)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::grid_exchange::dw"), n);
    J_ = decltype(J_)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::grid_exchange::J"), n);
    sel_ = decltype(sel_)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::grid_exchange::sel"), n);
    key_ = decltype(key_)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::grid_exchange::key"), n);
  }
  if (static_cast<int>(u_.extent(0)) < box.count()) {
    u_ = decltype(u_)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::grid_exchange::u"), box.count());
    dp_ = decltype(dp_)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::grid_exchange::dp"), box.count());
    nrm_ = decltype(nrm_)(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::grid_exchange::nrm"), box.count());
  }
  const spatial::CellGrid<Real> cg = coupling::exchange_cell_grid(g, box);
  const int selected = coupling::exchange_stencils(exec, n, particles_.x, g, box, cg, base_, w_, dw_, sel_, key_);
  if (selected == 0) return;
  spatial::build_cell_list(exec, key_, 0, selected, cg, cells_);
  const long active = coupling::exchange_nodes(exec, grid_.nodes, g, box, cg, cells_, sel_, base_, w_, particles_.v,
                                               particles_.mass, particles_.inv_mass, strength_, slip_, u_, nrm_, dp_);
  if (active == 0) return;
  node_exchanges_ += active;
  coupling::exchange_particles(exec, n, box, base_, w_, particles_.inv_mass, u_, nrm_, strength_, pic_, particles_.v);
  if (separation_ > Real(0)) {
    const Real m_ref = coupling::heaviest_node(exec, grid_.nodes);
    const long pushed = coupling::separation_particles(exec, n, grid_.nodes, g, box, base_, w_, dw_, particles_.mass,
                                                       particles_.inv_mass, m_ref, Real(kSurfaceOccupancy),
                                                       separation_, Real(1 / ctx.dt), particles_.v, J_);
    pushes_ += pushed;
    if (pushed > 0) coupling::separation_nodes(exec, grid_.nodes, g, box, cg, cells_, sel_, base_, w_, J_, dp_);
  }
  double dP[3];
  coupling::exchange_momentum(exec, box.count(), dp_, kMomentumQuantum, dP);
  for (int a = 0; a < 3; ++a) to_mpm_[a] += dP[a];
  exchanged_ += std::sqrt(dP[0] * dP[0] + dP[1] * dP[1] + dP[2] * dP[2]);
}

double GridExchangeCoupler::stable_dt(double cfl) const {
  // An external particle crosses at most cfl MPM cells per substep (the MPM solver's own bound
  // sees only its particles), while the two are in reach of each other (the last substep was
  // not skipped): far apart, a fast particle elsewhere need not shorten the step.
  if (!near_) return std::numeric_limits<double>::infinity();
  const double v = double(particles_.max_speed);
  if (!(v > 0) || !std::isfinite(v)) return std::numeric_limits<double>::infinity();
  return cfl * double(grid_.geom.dx) / v;
}

void GridExchangeCoupler::checkpoint(Checkpoint& c) {
  c.value("near", near_);
  c.value("pushes", pushes_);
  c.value("substeps", substeps_);
  c.value("launches", launches_);
  c.value("skipped", skipped_);
  c.value("node_exchanges", node_exchanges_);
  c.value("to_mpm", to_mpm_);
  c.value("exchanged", exchanged_);
}

nlohmann::json GridExchangeCoupler::counters() const {
  return {{"pair", pair_},
          {"substeps", substeps_},
          {"launches", launches_},
          {"skipped_broad_phase", skipped_},
          {"node_exchanges", node_exchanges_},
          {"separation_pushes", pushes_},
          {"momentum_to_mpm_Ns", {to_mpm_[0], to_mpm_[1], to_mpm_[2]}},
          {"momentum_exchanged_sum_Ns", exchanged_},
          {"strength", double(strength_)},
          {"separation", double(separation_)},
          {"transfer", pic_ ? "pic" : "flip"},
          {"slip", slip_ != 0}};
}

namespace {
CouplerInfo grid_exchange_info(const std::string& other) {
  CouplerInfo info;
  info.mechanism = "grid_exchange";
  info.first = "mpm";
  info.second = other;
  info.order = 20;
  info.create = [other](const Scene& scene, Solver& mpm, Solver& s) -> std::unique_ptr<Coupler> {
    GridFace* grid = mpm.grid_face();
    ParticleFace* particles = s.particle_face();
    if (!grid || !particles)
      throw InputError("grid_exchange coupler: the mpm solver has no grid face or " + other + " no particle face");
    return std::make_unique<GridExchangeCoupler>(grid_exchange_settings(scene), *grid, *particles, "mpm <-> " + other);
  };
  return info;
}
}  // namespace

void register_grid_exchange_coupler(CouplerRegistry& registry) {
  bool keys = false;  // the [coupling.grid_exchange] table is registered once, by the first entry
#if SPLATSIM_WITH_SPH
  {
    // After SPH's project: its velocities are final for the substep (pressure solved), and its
    // finish moves the particles with the exchanged ones while the MPM G2P reads the nodes.
    CouplerInfo info = grid_exchange_info("sph");
    info.slot = CouplingSlot::AfterProject;
    info.description = "MPM <-> SPH: common velocity at grid nodes, momentum back to the particles (SPEC 6.3)";
    info.scene_keys = register_grid_exchange_keys;
    keys = true;
    registry.add(std::move(info));
  }
#endif
#if SPLATSIM_WITH_XPBD
  {
    // After predict: XPBD's substeps all run in its project, starting from the exchanged velocities.
    CouplerInfo info = grid_exchange_info("xpbd");
    info.slot = CouplingSlot::AfterPredict;
    info.description = "MPM <-> XPBD: common velocity at grid nodes, momentum back to the particles (SPEC 6.3)";
    if (!keys) info.scene_keys = register_grid_exchange_keys;
    registry.add(std::move(info));
  }
#endif
  (void)keys;
}

}  // namespace splatsim
