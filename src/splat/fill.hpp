#pragma once
// From splats to particles (SPEC §2): fill the volume enclosed by a set of Gaussians with
// Poisson-disk particles, optionally topped up with ghost particles.
//
//   FillOptions o;
//   o.cell_size = 0.01;                      // dx, m (required)
//   FillResult f = fill_gaussians(cloud, select_gaussians(cloud, sel), o);
//   // f.positions (real particles first, then ghosts), f.is_ghost, f.volume, f.particle_volume
//
// Stages (each timed in FillResult::timings; the kernels are kernels/splat/opacity_field.hpp and
// kernels/sampling/poisson_disk.hpp, run on the engine's ExecSpace):
//  1. bounds   the box of the selected, valid Gaussians' centres, padded by
//              ceil(max_radius_cells) + 2 cells so the border cells of the grid carry no field
//              (no Gaussian reaches further than max_radius_cells cells from its centre).
//  2. upload   the selected Gaussians to the device (zero-copy on host backends).
//  3. field    d(x) at the cell centres (fixed-point, deterministic), with each Gaussian's box
//              clamped to max_radius_cells and principal sigmas floored at sigma_floor_cells dx.
//  4. inside   d > threshold, then (fill_cavities) every cell not 6-connected to the grid border
//              through non-inside cells is inside too.  inside_cells counts both.
//  5. sampling Poisson-disk, minimum distance spacing_cells * dx, inside the inside cells.
//  6. ghosts   (ghost_spacing > 0) a second Poisson-disk pass at minimum distance ghost_spacing
//              over the same cells, with the real particles as fixed points: ghosts are
//              >= ghost_spacing from every particle and the union is a Poisson-disk set at that
//              spacing -- the density a solver with that spacing expects.
//  7. download the particles to the host.
// V_total = inside_cells dx^3; V0 = V_total / N_total with N_total counting ghosts (SPEC §2.2).
//
// Deterministic: the same cloud, selection and options give bit-identical particles for any
// thread count (the field is accumulated in integers; the sampler is order-independent).
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "io/gaussian_cloud.hpp"
#include "scene/scene.hpp"

namespace splatsim {

struct FillOptions {
  double cell_size = 0;            // dx of the opacity grid, m (> 0, required)
  double threshold = 0.3;          // sigma_th: a cell is inside where d(x) > threshold
  double max_radius_cells = 4;     // clamp of a Gaussian's 3-sigma box half extent, cells
  double sigma_floor_cells = 0.5;  // principal sigmas raised to >= this * dx (0 = SPEC formula;
                                   // > 0 makes thin trained surface splats seal; see opacity_field.hpp)
  double spacing_cells = 0.5;      // Poisson-disk minimum distance, in cells (SPEC: 0.5 dx)
  std::uint64_t seed = 1;          // same seed, same particles (ghosts use a derived seed)
  double ghost_spacing = 0;        // m; 0 = no ghosts, else < spacing_cells * dx
  bool fill_cavities = true;       // the cavity rule of SPEC §2 (off only for diagnostics)
  int sampler_passes = 8;          // Poisson-disk passes x darts per cell per pass (<= 252 total)
  int sampler_attempts = 6;
  long long max_grid_cells = 1LL << 28;  // opacity-grid cells allowed (9 bytes each); more throws
  bool sample = true;              // false: stop after stage 4 (no particles), e.g. for a collider's occupancy
  bool keep_inside = false;        // copy the inside flags to FillResult::inside
};

struct FillTimings {  // seconds, fenced
  double bounds = 0, upload = 0, field = 0, inside = 0, sampling = 0, ghosts = 0, download = 0, total = 0;
};

struct FillResult {
  std::vector<Vec3d> positions;       // real particles (cell order), then ghosts
  std::vector<std::uint8_t> is_ghost; // 1 for ghosts, per particle
  std::size_t real_count = 0;
  std::size_t ghost_count = 0;

  // Grid.
  double cell_size = 0;                  // dx, m
  Vec3d grid_origin{0, 0, 0};            // lower corner of cell (0,0,0), m
  std::array<int, 3> grid_dims{0, 0, 0}; // cells per axis
  std::size_t threshold_cells = 0;       // d > threshold
  std::size_t cavity_cells = 0;          // enclosed cells added by the cavity rule
  std::size_t inside_cells = 0;          // threshold_cells + cavity_cells
  int cavity_rounds = 0;
  std::vector<std::uint8_t> inside;      // FillOptions::keep_inside: per cell (i * n1 + j) * n2 + k, 1 = inside

  // SPEC §2.2.
  double volume = 0;           // V_total = inside_cells * dx^3, m^3
  double particle_volume = 0;  // V0 = volume / (real_count + ghost_count), m^3 (0 if no particles)
  double spacing = 0;          // minimum distance of the real particles, m
  double ghost_spacing = 0;    // of the ghosts (to every particle), m

  // Gaussians.
  std::size_t gaussians = 0;       // selected
  std::size_t non_finite = 0;      // skipped: non-finite or degenerate (see opacity_field.hpp)
  std::size_t clamped = 0;         // 3-sigma box clamped to max_radius_cells
  long long field_cell_updates = 0;

  // Sampler.
  long long sampler_cells = 0;     // background cells (real pass)
  long long sampler_culled = 0;    // of which never visited (no inside cell overlaps them)
  int sampler_passes_run = 0;
  double sampler_seconds[3] = {0, 0, 0};  // setup (allocate + cull), dart phases, compaction

  FillTimings timings;
};

// Throws std::invalid_argument for bad options or a selected index >= cloud.count, and
// InputError when the grid would exceed max_grid_cells (dx too small for the selection's extent,
// often because stray Gaussians far away were selected).  An empty selection, or one whose
// Gaussians are all non-finite, gives an empty result.
FillResult fill_gaussians(const GaussianCloud& cloud, const std::vector<std::uint32_t>& selected,
                          const FillOptions& options);

}  // namespace splatsim
