#include "solvers/mpm/mpm_keys.hpp"

#include <stdexcept>

#include "scene/scene_table.hpp"
#include "solvers/mpm/materials.hpp"

namespace splatsim {

namespace {

// One registered material, seen from the host.
struct MaterialInfo {
  std::string name;
  std::vector<mpm::MaterialKey> keys;
  double (*wave_speed)(const double*, double);
  double (*viscosity)(const double*);
};

const std::vector<MaterialInfo>& materials() {
  static const std::vector<MaterialInfo> list = [] {
    std::vector<MaterialInfo> out;
    mpm::for_each_material(MpmMaterials{}, [&](auto m) {
      using M = decltype(m);
      out.push_back({M::name, std::vector<mpm::MaterialKey>(M::keys, M::keys + M::num_keys), &M::wave_speed,
                     &M::viscosity});
    });
    return out;
  }();
  return list;
}

int material_index(const std::string& model) {
  for (size_t i = 0; i < materials().size(); ++i)
    if (materials()[i].name == model) return static_cast<int>(i);
  return -1;
}

// "" when v is allowed, else the reason ("must be in (-1, 0.5)").
std::string range_error(const mpm::MaterialKey& k, double v) {
  const bool lo_ok = k.lo <= -mpm::kUnbounded || (k.lo_open ? v > k.lo : v >= k.lo);
  const bool hi_ok = k.hi >= mpm::kUnbounded || (k.hi_open ? v < k.hi : v <= k.hi);
  if (lo_ok && hi_ok) return "";
  if (k.hi >= mpm::kUnbounded) return std::string("must be ") + (k.lo_open ? "> " : ">= ") + fmt_number(k.lo);
  if (k.lo <= -mpm::kUnbounded) return std::string("must be ") + (k.hi_open ? "< " : "<= ") + fmt_number(k.hi);
  return std::string("must be in ") + (k.lo_open ? "(" : "[") + fmt_number(k.lo) + ", " + fmt_number(k.hi) +
         (k.hi_open ? ")" : "]");
}

std::vector<double> parse_material_values(const SceneTable& t, const MaterialInfo& m) {
  std::vector<double> values;
  for (const mpm::MaterialKey& k : m.keys) {
    const double v = k.required ? t.required_number(k.name) : t.number(k.name, k.default_value);
    const std::string why = range_error(k, v);
    t.check(why.empty(), k.name, why + ", got " + fmt_number(v));
    values.push_back(v);
  }
  return values;
}

Params parse_mpm_table(const SceneTable* own, const SceneTable& root, const Scene& scene) {
  MpmSettings m;
  if (own) m.cell_size = positive(*own, "cell_size", own->number("cell_size", m.cell_size));
  // The grid must have 4..1024 cells along each axis. Blame an explicit cell_size, else the
  // domain extent that made the grid too big or too small.
  SourceLoc where{root.file(), 1, 1};
  if (own) where = own->loc("cell_size");
  else if (auto d = root.table("domain")) where = d->loc("max");
  // Only a scene with MPM objects has the grid (cell_size alone also sets the fill grid of splat
  // rigid bodies, which has no such bound).
  for (int a = 0; a < 3 && objects_use_solver(root, "mpm", ObjectSpec{}.solver); ++a) {
    const double n = (scene.domain.max[a] - scene.domain.min[a]) / m.cell_size;
    if (n < 4 * (1 - 1e-9) || n > 1024 * (1 + 1e-9))
      throw SceneError(where, "mpm.cell_size",
                       std::string("the domain spans ") + fmt_number(n) + " cells along " + "xyz"[a] +
                           " (must be 4 to 1024 cells per axis)");
  }
  return Params::of(m);
}

Params parse_mpm_object(const SceneTable& t, ObjectSpec&, const KeyRegistry& keys) {
  t.required("material");
  const SceneTable m = *t.table("material");
  MpmObjectSpec spec;
  MpmMaterialSpec& mat = spec.material;
  if (auto model = m.string("model")) {
    const std::vector<std::string> known = keys.materials("mpm");
    m.check(keys.material("mpm", *model) != nullptr, "model",
            "must be one of " + join_names(known) + ", got \"" + *model + "\"");
    mat.model = *model;
  }
  const MaterialKeys* mk = keys.material("mpm", mat.model);
  if (!mk) m.fail("model", "this build has no MPM material \"" + mat.model + "\"");
  std::vector<std::string> allowed = {"model", "density"};
  allowed.insert(allowed.end(), mk->keys.begin(), mk->keys.end());
  m.allow_only(allowed);
  mat.density = positive(m, "density", m.required_number("density"));
  mat.values = *mk->parse(m).get<std::vector<double>>();
  mat.index = material_index(mat.model);
  return Params::of(spec);
}

}  // namespace

double MpmMaterialSpec::value(const std::string& key) const {
  const MaterialInfo& m = materials().at(static_cast<size_t>(index));
  for (size_t i = 0; i < m.keys.size(); ++i)
    if (key == m.keys[i].name) return values.at(i);
  throw std::out_of_range("material " + model + " has no key " + key);
}

double MpmMaterialSpec::viscosity() const { return materials().at(static_cast<size_t>(index)).viscosity(values.data()); }

double MpmMaterialSpec::wave_speed() const {
  return materials().at(static_cast<size_t>(index)).wave_speed(values.data(), density);
}

const MpmSettings& mpm_settings(const Scene& scene) {
  static const MpmSettings defaults;
  const Params* p = scene.table("mpm");
  const MpmSettings* s = p ? p->get<MpmSettings>() : nullptr;
  return s ? *s : defaults;
}

void set_mpm_settings(Scene& scene, const MpmSettings& settings) { scene.set_table("mpm", Params::of(settings)); }

const MpmObjectSpec& mpm_spec(const ObjectSpec& o) {
  const MpmObjectSpec* s = o.params.get<MpmObjectSpec>();
  if (!s) throw std::logic_error("object '" + o.name + "' has no MPM material (solver = \"" + o.solver + "\")");
  return *s;
}

void set_mpm_spec(ObjectSpec& o, MpmObjectSpec spec) { o.params = Params::of(std::move(spec)); }

MpmMaterialSpec make_mpm_material(const std::string& model, double density,
                                  const std::vector<std::pair<std::string, double>>& values) {
  const int index = material_index(model);
  if (index < 0) throw std::invalid_argument("no MPM material \"" + model + "\"");
  if (!(density > 0)) throw std::invalid_argument(model + ": density must be > 0");
  const MaterialInfo& m = materials()[static_cast<size_t>(index)];
  MpmMaterialSpec spec;
  spec.model = model;
  spec.density = density;
  spec.index = index;
  for (const mpm::MaterialKey& k : m.keys) {
    double v = k.default_value;
    bool given = false;
    for (const auto& [name, value] : values)
      if (name == k.name) v = value, given = true;
    if (k.required && !given) throw std::invalid_argument(model + ": missing " + k.name);
    const std::string why = range_error(k, v);
    if (!why.empty()) throw std::invalid_argument(model + ": " + k.name + " " + why + ", got " + fmt_number(v));
    spec.values.push_back(v);
  }
  for (const auto& [name, value] : values) {
    bool known = false;
    for (const mpm::MaterialKey& k : m.keys) known = known || name == k.name;
    if (!known) throw std::invalid_argument(model + ": unknown key " + name);
  }
  return spec;
}

void register_mpm_keys(KeyRegistry& keys) {
  keys.add_table({"mpm", "solver mpm", {"cell_size"}, "`[mpm]`", parse_mpm_table});
  ObjectKeys o;
  o.solver = "mpm";
  o.keys = common_object_keys();
  o.keys.push_back("material");
  o.doc_section = "`[[object]]`";
  o.own_keys = {"material"};
  o.parse = parse_mpm_object;
  keys.add_object(std::move(o));
  // Every material of MpmMaterials, with the keys its file declares.
  for (const MaterialInfo& m : materials()) {
    MaterialKeys mk;
    mk.solver = "mpm";
    mk.model = m.name;
    for (const mpm::MaterialKey& k : m.keys) mk.keys.emplace_back(k.name);
    mk.doc_section = "`model = \"" + m.name + "\"`";
    mk.parse = [m](const SceneTable& t) { return Params::of(parse_material_values(t, m)); };
    keys.add_material(std::move(mk));
  }
}

}  // namespace splatsim
