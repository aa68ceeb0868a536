#include "solvers/sph/sph_keys.hpp"

#include <cmath>
#include <stdexcept>

#include "scene/scene_table.hpp"

namespace splatsim {

namespace {

Params parse_sph_table(const SceneTable* own, const SceneTable& root, const Scene& scene) {
  SphSettings s;
  if (own) {
    const SceneTable& t = *own;
    s.particle_radius = positive(t, "particle_radius", t.number("particle_radius", s.particle_radius));
    if (t.has("support_radius")) {
      s.support_radius = *t.number("support_radius");
      t.check(s.support_radius >= 2 * s.particle_radius && s.support_radius <= 8 * s.particle_radius,
              "support_radius",
              "must be in [2, 8] x particle_radius = [" + fmt_number(2 * s.particle_radius) + ", " +
                  fmt_number(8 * s.particle_radius) + "] m, got " + fmt_number(s.support_radius));
    }
    const char* kernels[] = {"cubic_spline", "wendland_c2"};
    if (auto k = t.choice("kernel", {"cubic_spline", "wendland_c2"})) s.kernel = kernels[*k];
    const char* methods[] = {"dfsph", "wcsph"};
    if (auto m = t.choice("method", {"dfsph", "wcsph"})) s.method = methods[*m];
    s.density_tolerance = t.number("density_tolerance", s.density_tolerance);
    t.check(s.density_tolerance > 0 && s.density_tolerance <= 0.1, "density_tolerance",
            "must be in (0, 0.1] (a fraction: 1e-4 is 0.01 %), got " + fmt_number(s.density_tolerance));
    s.divergence_tolerance = t.number("divergence_tolerance", s.divergence_tolerance);
    t.check(s.divergence_tolerance > 0 && s.divergence_tolerance <= 0.1, "divergence_tolerance",
            "must be in (0, 0.1] (a fraction per substep), got " + fmt_number(s.divergence_tolerance));
    const std::int64_t it = t.integer("max_iterations").value_or(s.max_iterations);
    t.check(it >= 1 && it <= 10000, "max_iterations", "must be an integer in [1, 10000], got " + std::to_string(it));
    s.max_iterations = static_cast<int>(it);
  }
  // The neighbour-search grid: cells of size h over the domain, at most 1024 per axis.
  SourceLoc where{root.file(), 1, 1};
  if (own) where = own->loc("particle_radius");
  for (int a = 0; a < 3 && objects_use_solver(root, "sph", ObjectSpec{}.solver); ++a) {  // only with SPH objects
    const double n = (scene.domain.max[a] - scene.domain.min[a]) / s.support();
    if (n > 1024 * (1 + 1e-9))
      throw SceneError(where, "sph.particle_radius",
                       std::string("the domain spans ") + fmt_number(n) + " support radii along " + "xyz"[a] +
                           " (at most 1024: a larger particle_radius or a smaller domain)");
  }
  return Params::of(s);
}

Params parse_sph_object(const SceneTable& t, ObjectSpec& o, const KeyRegistry&) {
  t.required("material");
  const SceneTable m = *t.table("material");
  m.allow_only({"density", "viscosity", "xsph", "stiffness"});
  SphObjectSpec spec;
  SphMaterialSpec& mat = spec.material;
  mat.density = positive(m, "density", m.required_number("density"));
  mat.viscosity = m.number("viscosity", mat.viscosity);
  m.check(mat.viscosity >= 0, "viscosity", "must be >= 0 Pa s, got " + fmt_number(mat.viscosity));
  mat.xsph = in_closed(m, "xsph", m.number("xsph", mat.xsph), 0, 1);
  mat.stiffness = positive(m, "stiffness", m.number("stiffness", mat.stiffness));
  (void)o;
  return Params::of(spec);
}

}  // namespace

const SphSettings& sph_settings(const Scene& scene) {
  static const SphSettings defaults;
  const Params* p = scene.table("sph");
  const SphSettings* s = p ? p->get<SphSettings>() : nullptr;
  return s ? *s : defaults;
}

void set_sph_settings(Scene& scene, const SphSettings& settings) { scene.set_table("sph", Params::of(settings)); }

const SphObjectSpec& sph_spec(const ObjectSpec& o) {
  const SphObjectSpec* s = o.params.get<SphObjectSpec>();
  if (!s) throw std::logic_error("object '" + o.name + "' is not an SPH object (solver = \"" + o.solver + "\")");
  return *s;
}

void set_sph_spec(ObjectSpec& o, SphObjectSpec spec) { o.params = Params::of(std::move(spec)); }

void register_sph_keys(KeyRegistry& keys) {
  keys.add_table({"sph", "solver sph",
                  {"particle_radius", "support_radius", "kernel", "method", "density_tolerance",
                   "divergence_tolerance", "max_iterations"},
                  "`[sph]`", parse_sph_table});
  ObjectKeys o;
  o.solver = "sph";
  // Shapes and meshes (filled on a lattice of spacing 2 r): no splat selection, no Poisson-disk keys.
  o.keys = {"name", "solver", "shape", "center", "size", "radius", "height", "axis", "file", "scale", "rotation",
            "velocity", "color", "opacity", "material"};
  o.doc_section = "SPH objects";
  o.own_keys = {"material"};
  o.parse = parse_sph_object;
  keys.add_object(std::move(o));
}

}  // namespace splatsim
