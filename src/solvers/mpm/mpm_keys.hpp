#pragma once
// The MPM solver's scene keys: the [mpm] table, what a solver = "mpm" object adds to the common
// object keys ([object.material]), and the typed accessors of what the parser stored.
#include <string>
#include <vector>

#include "scene/keys.hpp"
#include "scene/scene.hpp"

namespace splatsim {

// [mpm]
struct MpmSettings {
  double cell_size = 0.02;  // grid spacing dx, m
};

// An MPM object's [object.material]: a registered material (src/solvers/mpm/materials.hpp),
// its density and its own key values in the order of the material's `keys`.
struct MpmMaterialSpec {
  std::string model = "fixed_corotated";
  double density = 1000;       // kg/m^3
  std::vector<double> values;  // the model's keys, in its order
  int index = 0;               // position of the model in MpmMaterials
  double value(const std::string& key) const;  // by key name; throws std::out_of_range
  double wave_speed() const;                   // m/s, bounds the explicit time step
  double viscosity() const;                    // Pa s (0: none), bounds it too
};

struct MpmObjectSpec {
  MpmMaterialSpec material;
};

// The [mpm] settings (defaults when the scene has none, e.g. a scene built in code).
const MpmSettings& mpm_settings(const Scene& scene);
void set_mpm_settings(Scene& scene, const MpmSettings& settings);

// An MPM object's block (throws std::logic_error if the object is not an MPM object).
const MpmObjectSpec& mpm_spec(const ObjectSpec& o);
void set_mpm_spec(ObjectSpec& o, MpmObjectSpec spec);
// A material by model name and key values, checked as the parser checks them (throws
// std::invalid_argument naming the key): for scenes built in code (bench, tests).
MpmMaterialSpec make_mpm_material(const std::string& model, double density,
                                  const std::vector<std::pair<std::string, double>>& values);

void register_mpm_keys(KeyRegistry& keys);

}  // namespace splatsim
