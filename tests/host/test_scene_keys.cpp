// Scene keys owned by solvers, materials and couplers (src/scene/keys.hpp): every registered key
// is documented in docs/scene-format.md, and new owners plug in without touching the parser.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "scene/keys.hpp"
#include "scene/scene.hpp"
#include "scene/scene_table.hpp"
#include "solvers/mpm/mpm_keys.hpp"
#include "solvers/rigid/rigid_keys.hpp"

using namespace splatsim;

namespace {

std::vector<std::string> doc_lines() {
  std::ifstream in(std::string(SPLATSIM_SOURCE_DIR) + "/docs/scene-format.md");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

int heading_level(const std::string& l) {
  int n = 0;
  while (n < int(l.size()) && l[size_t(n)] == '#') ++n;
  return n > 0 && n < int(l.size()) && l[size_t(n)] == ' ' ? n : 0;
}

// The key cells (first column) of the table rows under the heading that contains `section`,
// down to the next heading of the same or a higher level. Empty if there is no such heading.
std::vector<std::string> documented_keys(const std::vector<std::string>& doc, const std::string& section) {
  std::vector<std::string> cells;
  for (size_t i = 0; i < doc.size(); ++i) {
    const int level = heading_level(doc[i]);
    if (!level || doc[i].find(section) == std::string::npos) continue;
    for (size_t j = i + 1; j < doc.size(); ++j) {
      const int l = heading_level(doc[j]);
      if (l && l <= level) break;
      if (doc[j].rfind("| `", 0) == 0) cells.push_back(doc[j].substr(0, doc[j].find('|', 1)));
    }
    return cells;
  }
  return cells;
}

// `key`, `[object.key]` or `[[object.key...]]` in one of the key cells.
bool documents(const std::vector<std::string>& cells, const std::string& key) {
  const std::regex re("`(\\[\\[?object\\.)?" + key + "(\\]|\\.|`)");
  for (const std::string& c : cells)
    if (std::regex_search(c, re)) return true;
  return false;
}

void expect_documented(const std::vector<std::string>& doc, const std::string& owner, const std::string& section,
                       const std::vector<std::string>& keys) {
  const std::vector<std::string> cells = documented_keys(doc, section);
  ASSERT_FALSE(cells.empty()) << owner << ": no heading containing " << section << " with a key table in docs/scene-format.md";
  for (const std::string& k : keys) EXPECT_TRUE(documents(cells, k)) << owner << ": key `" << k << "` is not in the table under " << section;
}

SceneError parse_error(const std::string& text, const KeyRegistry& keys) {
  try {
    parse_scene(text, "keys.toml", keys);
  } catch (const SceneError& e) {
    return e;
  }
  throw std::runtime_error("parsed without error:\n" + text);
}

const char* kSphere = "[[object]]\nname = \"a\"\nshape = \"sphere\"\ncenter = [0.5, 0.5, 0.5]\nradius = 0.1\n";

}  // namespace

TEST(SceneKeys, EveryRegisteredKeyIsDocumented) {
  const std::vector<std::string> doc = doc_lines();
  ASSERT_GT(doc.size(), 100u);
  const KeyRegistry& keys = KeyRegistry::builtin();
  ASSERT_GE(keys.tables().size(), 2u);   // [mpm], [rigid], couplers' tables
  ASSERT_GE(keys.objects().size(), 2u);  // mpm, rigid
  ASSERT_GE(keys.all_materials().size(), 1u);
  for (const TableKeys& t : keys.tables()) expect_documented(doc, t.owner, t.doc_section, t.keys);
  for (const ObjectKeys& o : keys.objects()) expect_documented(doc, "solver " + o.solver, o.doc_section, o.own_keys);
  for (const MaterialKeys& m : keys.all_materials()) {
    expect_documented(doc, "material " + m.model, m.doc_section, m.keys);
    expect_documented(doc, "material " + m.model, "`[object.material]`", {"model", "density"});
  }
  // The check itself can fail: an undocumented key and a missing section are caught.
  EXPECT_FALSE(documents(documented_keys(doc, "`[mpm]`"), "no_such_key"));
  EXPECT_TRUE(documented_keys(doc, "no such section").empty());
}

TEST(SceneKeys, AFluidMaterialNeedsNoYoungsModulus) {
  // A material registered the way a fluid will be: its own keys only, no elastic moduli.
  KeyRegistry keys;
  register_mpm_keys(keys);
  keys.add_material({"mpm", "test_fluid", {"bulk_modulus", "gamma", "viscosity"}, "test_fluid",
                     [](const SceneTable& t) {
                       return Params::of(std::vector<double>{positive(t, "bulk_modulus", t.required_number("bulk_modulus")),
                                                             t.number("gamma", 7), t.number("viscosity", 0)});
                     }});
  const std::string fluid = std::string(kSphere) + "[object.material]\nmodel = \"test_fluid\"\ndensity = 998\nbulk_modulus = 2.2e5\n";
  const Scene s = parse_scene(fluid, "fluid.toml", keys);
  ASSERT_EQ(s.objects.size(), 1u);
  const MpmMaterialSpec& m = mpm_spec(s.objects[0]).material;
  EXPECT_EQ(m.model, "test_fluid");
  EXPECT_EQ(m.density, 998.0);
  EXPECT_EQ(m.values, (std::vector<double>{2.2e5, 7, 0}));
  // Young's modulus is not one of its keys: an error at that key, listing the fluid's keys.
  const SceneError e = parse_error(fluid + "youngs_modulus = 1e5\n", keys);
  EXPECT_EQ(e.key(), "object[0].material.youngs_modulus");
  EXPECT_EQ(e.loc().line, 10);
  EXPECT_NE(std::string(e.what()).find("unknown key (allowed: model, density, bulk_modulus, gamma, viscosity)"), std::string::npos)
      << e.what();
  // And the elastic material still demands its moduli.
  const SceneError need = parse_error(std::string(kSphere) + "material = { density = 1000, poisson_ratio = 0.3 }\n", keys);
  EXPECT_EQ(need.key(), "object[0].material.youngs_modulus");
  EXPECT_NE(std::string(need.what()).find("missing required key"), std::string::npos);
}

TEST(SceneKeys, ANewSolverAndCouplerTableNeedNoParserEdit) {
  struct ProbeSettings { double gain = 1; };
  struct ProbeObject { double stiffness = 0; };
  KeyRegistry keys;
  register_mpm_keys(keys);
  keys.add_table({"probe", "solver probe", {"gain"}, "", [](const SceneTable* own, const SceneTable&, const Scene&) {
                    ProbeSettings p;
                    if (own) p.gain = positive(*own, "gain", own->number("gain", p.gain));
                    return Params::of(p);
                  }});
  keys.add_table({"coupling.probe_mpm", "coupler probe_mpm", {"softness"}, "", [](const SceneTable* own, const SceneTable&, const Scene&) {
                    return Params::of(own ? own->number("softness", 0.5) : 0.5);
                  }});
  ObjectKeys o;
  o.solver = "probe";
  o.keys = common_object_keys();
  o.keys.push_back("stiffness");
  o.parse = [](const SceneTable& t, ObjectSpec&, const KeyRegistry&) {
    return Params::of(ProbeObject{positive(t, "stiffness", t.required_number("stiffness"))});
  };
  keys.add_object(o);

  const std::string text = "[probe]\ngain = 3\n[coupling.probe_mpm]\nsoftness = 0.25\n"
                           "[[object]]\nname = \"p\"\nsolver = \"probe\"\nshape = \"box\"\ncenter = [0.5, 0.5, 0.5]\n"
                           "size = [0.1, 0.1, 0.1]\nstiffness = 40\n";
  const Scene s = parse_scene(text, "probe.toml", keys);
  ASSERT_NE(s.table("probe"), nullptr);
  EXPECT_EQ(s.table("probe")->get<ProbeSettings>()->gain, 3.0);
  EXPECT_EQ(*s.table("coupling.probe_mpm")->get<double>(), 0.25);
  EXPECT_EQ(s.table("probe")->get<double>(), nullptr);  // typed access checks the type
  EXPECT_EQ(s.objects[0].params.get<ProbeObject>()->stiffness, 40.0);
  EXPECT_EQ(s.objects[0].shape.size, (Vec3d{0.1, 0.1, 0.1}));  // the common keys were read as usual
  // Absent tables still get their owner's defaults.
  const Scene d = parse_scene(text.substr(text.find("[[object]]")), "probe.toml", keys);
  EXPECT_EQ(d.table("probe")->get<ProbeSettings>()->gain, 1.0);
  EXPECT_EQ(*d.table("coupling.probe_mpm")->get<double>(), 0.5);

  // Unknown keys stay errors naming file, line and key: in the solver's table, the coupler's
  // table, under [coupling], in the object, and in the root (which lists the owners' tables).
  SceneError e = parse_error("[probe]\ngain = 3\nboost = 1\n" + text.substr(text.find("[[object]]")), keys);
  EXPECT_EQ(e.key(), "probe.boost");
  EXPECT_EQ(e.loc().line, 3);
  EXPECT_NE(std::string(e.what()).find("keys.toml:3:1: probe.boost: unknown key (allowed: gain)"), std::string::npos) << e.what();
  e = parse_error("[coupling.probe_mpm]\nsoft = 1\n" + text.substr(text.find("[[object]]")), keys);
  EXPECT_EQ(e.key(), "coupling.probe_mpm.soft");
  EXPECT_EQ(e.loc().line, 2);
  e = parse_error("[coupling.magic]\nx = 1\n" + text.substr(text.find("[[object]]")), keys);
  EXPECT_EQ(e.key(), "coupling.magic");
  EXPECT_NE(std::string(e.what()).find("unknown key (allowed: probe_mpm)"), std::string::npos) << e.what();
  e = parse_error(text + "stifness = 4\n", keys);
  EXPECT_EQ(e.key(), "object[0].stifness");
  EXPECT_EQ(e.loc().line, 12);
  e = parse_error("[sph]\nh = 1\n" + text.substr(text.find("[[object]]")), keys);
  EXPECT_EQ(e.key(), "sph");
  EXPECT_NE(std::string(e.what()).find("allowed: simulation, domain, mpm, probe, output, splat, object, collider, coupling)"),
            std::string::npos) << e.what();
  e = parse_error(std::string(kSphere) + "solver = \"sph\"\n", keys);
  EXPECT_EQ(e.key(), "object[0].solver");
  EXPECT_NE(std::string(e.what()).find("unknown solver 'sph' (this build has: mpm, probe)"), std::string::npos) << e.what();
}

TEST(SceneKeys, TypedAccessorsDefaultForScenesBuiltInCode) {
  Scene s;
  EXPECT_EQ(mpm_settings(s).cell_size, 0.02);
  EXPECT_EQ(rigid_settings(s).iterations, 50);
  set_mpm_settings(s, MpmSettings{0.05});
  EXPECT_EQ(mpm_settings(s).cell_size, 0.05);
  ObjectSpec o;
  EXPECT_THROW(mpm_spec(o), std::logic_error);
  set_mpm_spec(o, {make_mpm_material("fixed_corotated", 1000, {{"youngs_modulus", 1e5}, {"poisson_ratio", 0.3}})});
  EXPECT_NEAR(mpm_spec(o).material.wave_speed(), 11.602387022306427, 1e-12);
  EXPECT_THROW(rigid_spec(o), std::logic_error);
  EXPECT_THROW(make_mpm_material("fixed_corotated", 1000, {{"youngs_modulus", 1e5}, {"poisson_ratio", 0.5}}),
               std::invalid_argument);
  EXPECT_THROW(make_mpm_material("fixed_corotated", 1000, {{"youngs_modulus", 1e5}}), std::invalid_argument);
  EXPECT_THROW(make_mpm_material("no_such_material", 1000, {}), std::invalid_argument);  // unknown model
}
