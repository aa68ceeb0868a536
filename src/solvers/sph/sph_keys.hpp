#pragma once
// The SPH solver's scene keys: the [sph] table, what a solver = "sph" object adds to the common
// object keys ([object.material]), and the typed accessors of what the parser stored.
#include <string>

#include "scene/keys.hpp"
#include "scene/scene.hpp"

namespace splatsim {

// [sph]
struct SphSettings {
  double particle_radius = 0.01;  // r, m: particles start on a cubic lattice of spacing 2r
  double support_radius = 0;      // h, m (0: 4 r, SPlisHSPlasH's default)
  std::string kernel = "cubic_spline";  // or "wendland_c2"
  std::string method = "dfsph";         // or "wcsph"
  double density_tolerance = 1e-4;      // DFSPH: mean relative density error to stop at (0.01 %)
  double divergence_tolerance = 1e-3;   // DFSPH: mean relative density change per substep (0.1 %)
  int max_iterations = 100;             // DFSPH: per solve and substep
  double support() const { return support_radius > 0 ? support_radius : 4 * particle_radius; }
};

// An SPH object's [object.material].
struct SphMaterialSpec {
  double density = 1000;   // rest density rho0, kg/m^3
  double viscosity = 0;    // dynamic viscosity (Morris et al. 1997), Pa s
  double xsph = 0;         // XSPH velocity smoothing epsilon, [0, 1]
  double stiffness = 1000; // WCSPH Tait stiffness kappa = c0^2, m^2/s^2
};

struct SphObjectSpec {
  SphMaterialSpec material;
};

const SphSettings& sph_settings(const Scene& scene);
void set_sph_settings(Scene& scene, const SphSettings& settings);
const SphObjectSpec& sph_spec(const ObjectSpec& o);
void set_sph_spec(ObjectSpec& o, SphObjectSpec spec);

void register_sph_keys(KeyRegistry& keys);

}  // namespace splatsim
