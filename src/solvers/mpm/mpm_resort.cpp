// Periodic re-sort of the MPM particles into cell order on the device (kernels/spatial/
// cell_list.hpp): particles drift out of the order they were created in, and P2G/G2P touch
// neighbouring nodes from neighbouring particles only while the order holds. Each object's
// range is sorted on its own, so ranges stay contiguous; the permutation is deterministic, so
// results stay bit-identical for any thread count. Outputs keep the construction order through
// original_ (see export_order).
#include <algorithm>
#include <numeric>

#include "solvers/mpm/mpm_solver.hpp"

namespace splatsim {

void MpmSolver::maybe_resort(const StepContext& ctx) {
  if (sort_every_ > 0 && ctx.step % sort_every_ == 0) resort_particles(ctx.exec);
}

void MpmSolver::resort_particles(const ExecSpace& exec) {
  const int n = particles_.size();
  if (n == 0) return;
  // The grid's cells (node i at the low corner), so shapes sorted at creation (by the same
  // cells, src/solvers/mpm/mpm_setup.cpp) give the identity on the first call.
  int cells[3];
  for (int a = 0; a < 3; ++a) cells[a] = geom_.n[a] - 1;
  const auto g = spatial::make_cell_grid(geom_.origin, geom_.dx, cells);
  if (static_cast<int>(sort_order_.extent(0)) != n)
    sort_order_ = Kokkos::View<int*, Device>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::mpm::sort_order"), n);
  for (const ObjectRange& o : objects_) {
    spatial::build_cell_list(exec, particles_.x, o.begin, o.end, g, cells_);
    Kokkos::deep_copy(exec, Kokkos::subview(sort_order_, Kokkos::make_pair(o.begin, o.end)), cells_.order);
  }
  // Already in order (a resting body): nothing to move.
  const auto order = sort_order_;
  int moved = 0;
  Kokkos::parallel_reduce(
      "splatsim::mpm::sort_moved", Kokkos::RangePolicy<ExecSpace>(exec, 0, n),
      KOKKOS_LAMBDA(const int k, int& m) { m += order(k) != k; }, moved);
  if (moved > 0) permute_particles(exec, sort_order_);
}

namespace {
template <class T>
void permute_host(std::vector<T>& v, const std::vector<int>& order) {
  if (v.empty()) return;
  std::vector<T> out(v.size());
  for (size_t k = 0; k < order.size(); ++k) out[k] = v[static_cast<size_t>(order[k])];
  v.swap(out);
}
}  // namespace

void MpmSolver::permute_particles(const ExecSpace& exec, const Kokkos::View<int*, Device>& order) {
  const int n = particles_.size();
  if (static_cast<int>(original_.extent(0)) != n) {  // first permutation: start from the identity
    original_ = Kokkos::View<int*, Device>("splatsim::mpm::original_index", n);
    const auto orig = original_;
    Kokkos::parallel_for(
        "splatsim::mpm::original_index", Kokkos::RangePolicy<ExecSpace>(exec, 0, n),
        KOKKOS_LAMBDA(const int p) { orig(p) = p; });
  }
  // EVERY per-particle array is listed here: a new per-particle View (e.g. a material's extra
  // state) is one more line, or it silently stays in the old order. Views with no rows (the
  // plastic slots when no material needs them) are skipped.
  const auto gather = [&](const auto& v) {
    if (static_cast<int>(v.extent(0)) == n) spatial::apply_permutation(exec, order, v);
  };
  gather(particles_.x);
  gather(particles_.v);
  gather_kinematic(exec, order);  // F and J, which cover a prefix and the rest of the particles
  gather(particles_.C);
  gather(particles_.mass);
  gather(particles_.vol0);
  gather(particles_.plastic);
  gather(particles_.object);
  gather(original_);
  // Host-side per-particle vectors.
  if (!ghost_.empty() || !colour_source_.empty()) {
    const auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), order);
    const std::vector<int> ho(h.data(), h.data() + h.extent(0));
    permute_host(ghost_, ho);
    permute_host(colour_source_, ho);
  }
}

namespace mpm_detail {
// order(jb + k) - jb for k in [0, n - jb): the permutation of the rows counted from jb. A free
// function: nvcc takes no extended lambda in a private member function.
Kokkos::View<int*, Device> shifted_order(const ExecSpace& exec, const Kokkos::View<int*, Device>& order, int jb, int n) {
  Kokkos::View<int*, Device> shifted(Kokkos::view_alloc(Kokkos::WithoutInitializing, "splatsim::mpm::J_order"), n - jb);
  Kokkos::parallel_for(
      "splatsim::mpm::J_order", Kokkos::RangePolicy<ExecSpace>(exec, 0, n - jb),
      KOKKOS_LAMBDA(const int k) { shifted(k) = order(jb + k) - jb; });
  return shifted;
}
}  // namespace mpm_detail

// F rows are particles [0, j_begin), J rows the particles from j_begin on; a permutation keeps
// every particle in its object's range, so it maps each part onto itself.
void MpmSolver::gather_kinematic(const ExecSpace& exec, const Kokkos::View<int*, Device>& order) {
  const int jb = particles_.j_begin, n = particles_.size();
  if (jb > 0) spatial::apply_permutation(exec, Kokkos::subview(order, Kokkos::make_pair(0, jb)), particles_.F);
  if (n > jb) {  // J's rows are counted from j_begin: the same permutation, shifted
    spatial::apply_permutation(exec, mpm_detail::shifted_order(exec, order, jb, n), particles_.J);
  }
}

std::size_t MpmSolver::resort_device_bytes() const {
  if (sort_every_ <= 0) return 0;
  const size_t n = static_cast<size_t>(particles_.size());
  size_t largest_range = 0;
  for (const ObjectRange& o : objects_) largest_range = std::max(largest_range, static_cast<size_t>(o.end - o.begin));
  const size_t cells = static_cast<size_t>(geom_.n[0] - 1) * size_t(geom_.n[1] - 1) * size_t(geom_.n[2] - 1);
  // original index, sort order, cell keys and order of the largest range, counts and starts,
  // and the transient gather scratch of the largest per-particle View (C, n x 9).
  return (2 * n + 2 * largest_range + 2 * cells + 1) * sizeof(int) + n * 9 * sizeof(Real);
}

std::vector<int> MpmSolver::export_order() const {
  std::vector<int> at(static_cast<size_t>(particles_.size()));
  if (original_.extent(0) == 0) {
    std::iota(at.begin(), at.end(), 0);
    return at;
  }
  const auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), original_);
  for (size_t p = 0; p < at.size(); ++p) at[static_cast<size_t>(h(p))] = static_cast<int>(p);
  return at;
}

int MpmSolver::original_index(int p) const {
  if (original_.extent(0) == 0 || p < 0) return p;
  int q = p;
  Kokkos::deep_copy(Kokkos::View<int, Kokkos::HostSpace>(&q), Kokkos::subview(original_, p));
  return q;
}

}  // namespace splatsim
