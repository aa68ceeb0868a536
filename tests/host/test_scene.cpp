// Scene parsing and validation (docs/scene-format.md), and the shape/material helpers.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "kernels/mpm/materials/fixed_corotated.hpp"
#include "scene/scene.hpp"
#include "solvers/mpm/mpm_keys.hpp"

using namespace splatsim;

namespace {

constexpr double kPi = 3.14159265358979323846;
using FC = mpm::FixedCorotated;

std::string fixture(const std::string& name) {
  return std::string(SPLATSIM_SOURCE_DIR) + "/tests/host/data/bad_scenes/" + name + ".toml";
}

testing::AssertionResult has(const std::string& haystack, const std::string& needle) {
  if (haystack.find(needle) != std::string::npos) return testing::AssertionSuccess();
  return testing::AssertionFailure() << "\"" << haystack << "\" does not contain \"" << needle << "\"";
}

// Loads a fixture from tests/host/data/bad_scenes/ that must fail.
SceneError bad_file(const std::string& name) {
  try {
    load_scene(fixture(name));
  } catch (const SceneError& e) {
    return e;
  }
  throw std::runtime_error(name + ".toml loaded without error");
}

// Parses inline text that must fail.
SceneError bad_text(const std::string& text) {
  try {
    parse_scene(text, "inline.toml");
  } catch (const SceneError& e) {
    return e;
  }
  throw std::runtime_error("scene parsed without error:\n" + text);
}

// A valid object, appended after the lines under test (so their line numbers stay small).
const std::string kObject = R"(
[[object]]
name = "a"
shape = "sphere"
center = [0.5, 0.5, 0.5]
radius = 0.1
material = { density = 1000, youngs_modulus = 1e5, poisson_ratio = 0.3 }
)";

const char* kFullScene = R"(# full scene
[simulation]
duration = 2.0
fps = 24
max_dt = 5e-4
cfl = 0.5
gravity = [0, 0, -9.81]

[domain]
min = [-1, 0, 0]
max = [1, 1, 2]
boundary = "friction"
friction = 0.3

[mpm]
cell_size = 0.025

[output]
dir = "out/jelly"
ply = false
hdf5 = true
every = 2

[[object]]
name = "jelly"
solver = "mpm"
shape = "box"
center = [0.5, 0.5, 0.3]
size = [0.2, 0.2, 0.2]
velocity = [1, 0, 0]
color = [0.9, 0.3, 0.3]
opacity = 0.5
sample_spacing = 0.75
seed = 7

[object.material]
model = "fixed_corotated"
density = 1000
youngs_modulus = 1e5
poisson_ratio = 0.3

[[object]]
name = "rod-2.b"
shape = "cylinder"
center = [0, 0.5, 1]
radius = 0.1
height = 0.4
axis = "x"
material = { density = 500, youngs_modulus = 2e6, poisson_ratio = 0.25 }
)";

}  // namespace

TEST(Scene, FullSceneParsesExactly) {
  const Scene s = parse_scene(kFullScene, "scenes/full.toml");
  EXPECT_EQ(s.path, "scenes/full.toml");
  EXPECT_EQ(s.sim.duration, 2.0);
  EXPECT_EQ(s.sim.fps, 24.0);
  EXPECT_EQ(s.sim.max_dt, 5e-4);
  EXPECT_EQ(s.sim.cfl, 0.5);
  EXPECT_EQ(s.sim.gravity, (Vec3d{0, 0, -9.81}));
  EXPECT_EQ(s.domain.min, (Vec3d{-1, 0, 0}));
  EXPECT_EQ(s.domain.max, (Vec3d{1, 1, 2}));
  EXPECT_EQ(s.domain.boundary, WallKind::Friction);
  EXPECT_EQ(s.domain.friction, 0.3);
  EXPECT_EQ(mpm_settings(s).cell_size, 0.025);
  EXPECT_EQ(s.output.dir, "out/jelly");
  EXPECT_FALSE(s.output.ply);
  EXPECT_TRUE(s.output.hdf5);
  EXPECT_EQ(s.output.every, 2);
  ASSERT_EQ(s.objects.size(), 2u);

  const ObjectSpec& a = s.objects[0];
  EXPECT_EQ(a.name, "jelly");
  EXPECT_EQ(a.solver, "mpm");
  EXPECT_EQ(a.solver_loc.file, "scenes/full.toml");
  EXPECT_EQ(a.solver_loc.line, 26);
  EXPECT_EQ(a.solver_loc.column, 10);
  EXPECT_EQ(a.loc.line, 24);
  EXPECT_EQ(a.shape.kind, ShapeKind::Box);
  EXPECT_EQ(a.shape.center, (Vec3d{0.5, 0.5, 0.3}));
  EXPECT_EQ(a.shape.size, (Vec3d{0.2, 0.2, 0.2}));
  EXPECT_EQ(a.velocity, (Vec3d{1, 0, 0}));
  EXPECT_EQ(a.color, (Vec3d{0.9, 0.3, 0.3}));
  EXPECT_EQ(a.opacity, 0.5);
  EXPECT_EQ(a.sample_spacing, 0.75);
  EXPECT_EQ(a.seed, 7u);
  const MpmMaterialSpec& am = mpm_spec(a).material;
  EXPECT_EQ(am.model, "fixed_corotated");
  EXPECT_EQ(am.density, 1000.0);
  EXPECT_EQ(am.value("youngs_modulus"), 1e5);
  EXPECT_EQ(am.value("poisson_ratio"), 0.3);
  const double amu = FC::lame_mu(1e5, 0.3), ala = FC::lame_lambda(1e5, 0.3);
  EXPECT_NEAR(amu, 38461.538461538461, 1e-8);
  EXPECT_NEAR(ala, 57692.307692307692, 1e-8);
  EXPECT_NEAR(am.wave_speed(), 11.602387022306427, 1e-12);
  EXPECT_NEAR(am.wave_speed(), std::sqrt((ala + 2 * amu) / am.density), 1e-12);

  // The second object: a cylinder along x, everything else defaulted.
  const ObjectSpec& b = s.objects[1];
  EXPECT_EQ(b.name, "rod-2.b");
  EXPECT_EQ(b.solver, "mpm");
  EXPECT_EQ(b.solver_loc.line, 42);  // no `solver` key: the [[object]] header
  EXPECT_EQ(b.loc.line, 42);
  EXPECT_EQ(b.shape.kind, ShapeKind::Cylinder);
  EXPECT_EQ(b.shape.axis, 0);
  EXPECT_EQ(b.shape.radius, 0.1);
  EXPECT_EQ(b.shape.height, 0.4);
  EXPECT_EQ(b.velocity, (Vec3d{0, 0, 0}));
  EXPECT_EQ(b.color, (Vec3d{0.8, 0.8, 0.8}));
  EXPECT_EQ(b.opacity, 0.95);
  EXPECT_EQ(b.sample_spacing, 0.5);
  EXPECT_EQ(b.seed, 1u);
  const MpmMaterialSpec& bm = mpm_spec(b).material;
  EXPECT_EQ(bm.model, "fixed_corotated");
  EXPECT_EQ(bm.density, 500.0);
  EXPECT_NEAR(FC::lame_mu(bm.value("youngs_modulus"), bm.value("poisson_ratio")), 800000.0, 1e-6);
  EXPECT_NEAR(FC::lame_lambda(bm.value("youngs_modulus"), bm.value("poisson_ratio")), 800000.0, 1e-6);
  EXPECT_NEAR(bm.wave_speed(), 69.2820323027551, 1e-10);
}

TEST(Scene, DefaultsForOmittedTables) {
  const Scene s = parse_scene(kObject, "min.toml");
  EXPECT_EQ(s.sim.duration, 1.0);
  EXPECT_EQ(s.sim.fps, 30.0);
  EXPECT_EQ(s.sim.max_dt, 1e-3);
  EXPECT_EQ(s.sim.cfl, 0.4);
  EXPECT_EQ(s.sim.gravity, (Vec3d{0, 0, -9.81}));
  EXPECT_EQ(s.domain.min, (Vec3d{0, 0, 0}));
  EXPECT_EQ(s.domain.max, (Vec3d{1, 1, 1}));
  EXPECT_EQ(s.domain.boundary, WallKind::Slip);
  EXPECT_EQ(s.domain.friction, 0.0);
  EXPECT_EQ(mpm_settings(s).cell_size, 0.02);
  EXPECT_EQ(s.output.dir, "");
  EXPECT_TRUE(s.output.ply);
  EXPECT_TRUE(s.output.hdf5);
  EXPECT_EQ(s.output.every, 1);
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].shape.kind, ShapeKind::Sphere);
  EXPECT_EQ(s.objects[0].shape.radius, 0.1);
}

TEST(Scene, LoadsFromFile) {
  // Every bad fixture is this valid base scene with one change.
  const std::string path = std::string(SPLATSIM_SOURCE_DIR) + "/tests/host/data/bad_scenes/valid_base.toml";
  const Scene s = load_scene(path);
  EXPECT_EQ(s.path, path);
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].name, "jelly");
  EXPECT_EQ(s.objects[0].shape.size, (Vec3d{0.2, 0.2, 0.2}));
}

TEST(Shape, Box) {
  Shape s;
  s.kind = ShapeKind::Box;
  s.center = {1, 2, 3};
  s.size = {2, 4, 6};
  EXPECT_DOUBLE_EQ(s.volume(), 48.0);
  EXPECT_TRUE(s.contains({1, 2, 3}));
  EXPECT_TRUE(s.contains({1.99, 3.99, 5.99}));
  EXPECT_TRUE(s.contains({0, 0, 0}));  // faces are inside
  EXPECT_FALSE(s.contains({2.01, 2, 3}));
  EXPECT_FALSE(s.contains({1, 2, 6.01}));
  const Aabb b = s.bounds();
  EXPECT_EQ(b.lo, (Vec3d{0, 0, 0}));
  EXPECT_EQ(b.hi, (Vec3d{2, 4, 6}));
}

TEST(Shape, Sphere) {
  Shape s;
  s.kind = ShapeKind::Sphere;
  s.center = {0, 0, 0};
  s.radius = 0.5;
  EXPECT_DOUBLE_EQ(s.volume(), kPi / 6);
  EXPECT_TRUE(s.contains({0.28, 0.28, 0.28}));   // |p|^2 = 0.2352
  EXPECT_FALSE(s.contains({0.3, 0.3, 0.3}));     // |p|^2 = 0.27 > 0.25
  EXPECT_TRUE(s.contains({0, 0, -0.5}));
  const Aabb b = s.bounds();
  EXPECT_EQ(b.lo, (Vec3d{-0.5, -0.5, -0.5}));
  EXPECT_EQ(b.hi, (Vec3d{0.5, 0.5, 0.5}));
}

TEST(Shape, Cylinder) {
  Shape s;
  s.kind = ShapeKind::Cylinder;
  s.center = {0, 0, 0};
  s.radius = 0.5;
  s.height = 2;
  s.axis = 1;  // y
  EXPECT_DOUBLE_EQ(s.volume(), kPi / 2);
  EXPECT_TRUE(s.contains({0.4, 0.9, 0.2}));   // r^2 = 0.2, |y| = 0.9
  EXPECT_FALSE(s.contains({0.4, 1.1, 0}));    // past the cap
  EXPECT_FALSE(s.contains({0.4, 0, 0.4}));    // r^2 = 0.32 > 0.25
  const Aabb b = s.bounds();
  EXPECT_EQ(b.lo, (Vec3d{-0.5, -1, -0.5}));
  EXPECT_EQ(b.hi, (Vec3d{0.5, 1, 0.5}));
  s.axis = 2;
  EXPECT_TRUE(s.contains({0, 0.4, 0.9}));
  EXPECT_EQ(s.bounds().hi, (Vec3d{0.5, 0.5, 1}));
}

TEST(Shape, AabbContains) {
  const Aabb dom{{0, 0, 0}, {1, 1, 1}};
  EXPECT_TRUE(dom.contains({{0, 0, 0}, {1, 1, 1}}));
  EXPECT_TRUE(dom.contains({{0.2, 0.2, 0.2}, {0.4, 0.4, 0.4}}));
  EXPECT_FALSE(dom.contains({{-0.1, 0.2, 0.2}, {0.4, 0.4, 0.4}}));
  EXPECT_FALSE(dom.contains({{0.2, 0.2, 0.2}, {0.4, 0.4, 1.1}}));
}

// ---- bad input: one test per case, each checking the line and the key ----

TEST(SceneErrors, MessageFormat) {
  const SceneError e({"scenes/x.toml", 12, 1}, "object[0].material.poisson_ratio",
                     "must be in (-1, 0.5), got 0.5");
  EXPECT_STREQ(e.what(),
               "scenes/x.toml:12:1: object[0].material.poisson_ratio: must be in (-1, 0.5), got 0.5");
  const InputError& base = e;  // the CLI catches InputError
  EXPECT_STREQ(base.what(), e.what());
}

TEST(SceneErrors, UnknownKey) {
  const SceneError e = bad_file("unknown_key");
  EXPECT_EQ(e.loc().line, 11);
  EXPECT_EQ(e.key(), "object[0].colour");
  EXPECT_TRUE(has(e.what(), "unknown key (allowed: name, solver, shape, center, size, radius"));
}

TEST(SceneErrors, UnknownTopLevelTable) {
  const SceneError e = bad_file("unknown_top_key");
  EXPECT_EQ(e.loc().line, 2);
  EXPECT_EQ(e.key(), "simulaton");
  // Solvers' tables ([mpm], [rigid], [sph], ...) come after the common ones, in registration order.
  EXPECT_TRUE(has(e.what(), "unknown key (allowed: simulation, domain, mpm, rigid, "));
  EXPECT_TRUE(has(e.what(), ", output, splat, object, collider"));
}

TEST(SceneErrors, UnknownKeyInSection) {
  const SceneError e = bad_text("[simulation]\nfps = 30\ndt = 0.1\n" + kObject);
  EXPECT_EQ(e.loc().line, 3);
  EXPECT_EQ(e.key(), "simulation.dt");
  EXPECT_TRUE(has(e.what(), "allowed: duration, fps, max_dt, cfl, gravity"));
}

TEST(SceneErrors, WrongType) {
  const SceneError e = bad_file("wrong_type");
  EXPECT_EQ(e.loc().line, 3);
  EXPECT_EQ(e.loc().column, 7);
  EXPECT_EQ(e.key(), "simulation.fps");
  EXPECT_TRUE(has(e.what(), "simulation.fps: expected a number, got string"));
}

TEST(SceneErrors, YoungsModulusNotPositive) {
  const SceneError e = bad_file("youngs_zero");
  EXPECT_EQ(e.loc().line, 14);
  EXPECT_EQ(e.key(), "object[0].material.youngs_modulus");
  EXPECT_TRUE(has(e.what(), "must be > 0, got 0"));
}

TEST(SceneErrors, PoissonRatioHalf) {
  const SceneError e = bad_file("poisson_half");
  EXPECT_EQ(e.loc().line, 15);
  EXPECT_EQ(e.key(), "object[0].material.poisson_ratio");
  EXPECT_EQ(std::string(e.what()), fixture("poisson_half") +
                                       ":15:17: object[0].material.poisson_ratio: must be in "
                                       "(-1, 0.5), got 0.5");
}

TEST(SceneErrors, PoissonRatioMinusOne) {
  const SceneError e = bad_file("poisson_minus_one");
  EXPECT_EQ(e.loc().line, 15);
  EXPECT_EQ(e.key(), "object[0].material.poisson_ratio");
  EXPECT_TRUE(has(e.what(), "must be in (-1, 0.5), got -1"));
}

TEST(SceneErrors, DensityNotPositive) {
  const SceneError e = bad_file("density_negative");
  EXPECT_EQ(e.loc().line, 13);
  EXPECT_EQ(e.key(), "object[0].material.density");
  EXPECT_TRUE(has(e.what(), "must be > 0, got -5"));
}

TEST(SceneErrors, FpsNotPositive) {
  const SceneError e = bad_file("fps_zero");
  EXPECT_EQ(e.loc().line, 3);
  EXPECT_EQ(e.key(), "simulation.fps");
  EXPECT_TRUE(has(e.what(), "must be > 0, got 0"));
}

TEST(SceneErrors, ObjectOutsideDomain) {
  const SceneError e = bad_file("outside_domain");
  EXPECT_EQ(e.loc().line, 9);
  EXPECT_EQ(e.key(), "object[0].center");
  EXPECT_TRUE(has(e.what(), "sticks out on the +z side (shape z max 1.05 > domain.max 1)"));
}

TEST(SceneErrors, ObjectOutsideDomainLowSide) {
  const SceneError e = bad_text(
      "[domain]\nmin = [-1, 0, 0]\n\n[[object]]\nname = \"c\"\nshape = \"cylinder\"\n"
      "center = [-0.9, 0.5, 0.5]\nradius = 0.1\nheight = 0.4\naxis = \"x\"\n"
      "material = { density = 1, youngs_modulus = 1, poisson_ratio = 0 }\n");
  EXPECT_EQ(e.loc().line, 7);
  EXPECT_EQ(e.key(), "object[0].center");
  EXPECT_TRUE(has(e.what(), "-x side (shape x min -1.1 < domain.min -1)"));
}

TEST(SceneErrors, MissingRequiredKey) {
  const SceneError e = bad_file("missing_name");
  EXPECT_EQ(e.loc().line, 6);  // the [[object]] header
  EXPECT_EQ(e.key(), "object[0].name");
  EXPECT_TRUE(has(e.what(), "missing required key"));
}

TEST(SceneErrors, MissingMaterial) {
  const SceneError e = bad_text("[[object]]\nname = \"a\"\nshape = \"sphere\"\n"
                                "center = [0.5, 0.5, 0.5]\nradius = 0.1\n");
  EXPECT_EQ(e.loc().line, 1);
  EXPECT_EQ(e.key(), "object[0].material");
  EXPECT_TRUE(has(e.what(), "missing required key"));
}

TEST(SceneErrors, MalformedToml) {
  const SceneError e = bad_file("malformed");
  EXPECT_EQ(e.loc().line, 4);
  EXPECT_EQ(e.key(), "");
  EXPECT_TRUE(has(e.what(), fixture("malformed") + ":4:6: invalid TOML: "));
}

TEST(SceneErrors, MissingFile) {
  try {
    load_scene("no/such/scene.toml");
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.loc().line, 0);
    EXPECT_EQ(e.key(), "");
    EXPECT_STREQ(e.what(), "no/such/scene.toml:0:0: cannot open scene file");
  }
  // A directory is not a scene file either.
  EXPECT_THROW(load_scene(SPLATSIM_SOURCE_DIR), SceneError);
}

TEST(SceneErrors, DuplicateName) {
  const SceneError e = bad_file("duplicate_name");
  EXPECT_EQ(e.loc().line, 18);
  EXPECT_EQ(e.key(), "object[1].name");
  EXPECT_TRUE(has(e.what(), "duplicate object name \"jelly\" (first used by the object at line 6)"));
}

TEST(SceneErrors, WrongShapeKey) {
  const SceneError e = bad_file("wrong_shape_key");
  EXPECT_EQ(e.loc().line, 11);
  EXPECT_EQ(e.key(), "object[0].radius");
  EXPECT_TRUE(has(e.what(), "not allowed for shape \"box\" (box takes: size)"));
}

TEST(SceneErrors, ArrayOfWrongLength) {
  const SceneError e = bad_file("wrong_length");
  EXPECT_EQ(e.loc().line, 9);
  EXPECT_EQ(e.key(), "object[0].center");
  EXPECT_TRUE(has(e.what(), "expected an array of 3 numbers, got 2 element(s)"));
}

TEST(SceneErrors, ArrayElementNotANumber) {
  const SceneError e = bad_text("[simulation]\ngravity = [0, 0,\n  \"down\"]\n" + kObject);
  EXPECT_EQ(e.loc().line, 3);  // the element's own line
  EXPECT_EQ(e.key(), "simulation.gravity");
  EXPECT_TRUE(has(e.what(), "element 2 is a string"));
}

TEST(SceneErrors, NonFiniteNumber) {
  const SceneError e = bad_text("[simulation]\nduration = inf\n" + kObject);
  EXPECT_EQ(e.loc().line, 2);
  EXPECT_EQ(e.key(), "simulation.duration");
  EXPECT_TRUE(has(e.what(), "must be finite, got inf"));
  const SceneError v = bad_text("[domain]\nmin = [0, nan, 0]\n" + kObject);
  EXPECT_EQ(v.key(), "domain.min");
  EXPECT_TRUE(has(v.what(), "element 1 must be finite"));
}

TEST(SceneErrors, IntegerExpected) {
  const SceneError e = bad_text("[output]\nevery = 1.5\n" + kObject);
  EXPECT_EQ(e.loc().line, 2);
  EXPECT_EQ(e.key(), "output.every");
  EXPECT_TRUE(has(e.what(), "expected an integer, got float"));
}

TEST(SceneErrors, IntegerAcceptedForFloat) {
  const Scene s = parse_scene("[simulation]\nduration = 3\n" + kObject, "inline.toml");
  EXPECT_EQ(s.sim.duration, 3.0);
}

TEST(SceneErrors, CflOutOfRange) {
  const SceneError e = bad_text("[simulation]\ncfl = 1.5\n" + kObject);
  EXPECT_EQ(e.loc().line, 2);
  EXPECT_EQ(e.key(), "simulation.cfl");
  EXPECT_TRUE(has(e.what(), "must be in (0, 1], got 1.5"));
}

TEST(SceneErrors, DomainMaxNotAboveMin) {
  const SceneError e = bad_text("[domain]\nmin = [0, 0, 0]\nmax = [1, 0, 1]\n" + kObject);
  EXPECT_EQ(e.loc().line, 3);
  EXPECT_EQ(e.key(), "domain.max");
  EXPECT_TRUE(has(e.what(), "y max 0 <= min 0"));
}

TEST(SceneErrors, BadBoundaryName) {
  const SceneError e = bad_text("[domain]\nboundary = \"sticky \"\n" + kObject);
  EXPECT_EQ(e.loc().line, 2);
  EXPECT_EQ(e.key(), "domain.boundary");
  EXPECT_TRUE(has(e.what(), "must be one of sticky, slip, friction, got \"sticky \""));
}

TEST(SceneErrors, FrictionNeedsFrictionBoundary) {
  const SceneError e = bad_text("[domain]\nboundary = \"slip\"\nfriction = 0.2\n" + kObject);
  EXPECT_EQ(e.loc().line, 3);
  EXPECT_EQ(e.key(), "domain.friction");
  EXPECT_TRUE(has(e.what(), "only allowed when domain.boundary = \"friction\""));
  const SceneError n = bad_text("[domain]\nboundary = \"friction\"\nfriction = -0.1\n" + kObject);
  EXPECT_EQ(n.key(), "domain.friction");
  EXPECT_TRUE(has(n.what(), "must be >= 0, got -0.1"));
}

TEST(SceneErrors, TooFewAndTooManyCells) {
  const SceneError few = bad_text("[mpm]\ncell_size = 0.5\n" + kObject);
  EXPECT_EQ(few.loc().line, 2);
  EXPECT_EQ(few.key(), "mpm.cell_size");
  EXPECT_TRUE(has(few.what(), "spans 2 cells along x"));
  const SceneError many = bad_text("[domain]\nmax = [1, 1, 30]\n" + kObject);  // 0.02 default
  EXPECT_EQ(many.loc().line, 2);  // no [mpm]: blame the domain extent
  EXPECT_EQ(many.key(), "mpm.cell_size");
  EXPECT_TRUE(has(many.what(), "spans 1500 cells along z"));
}

TEST(SceneErrors, NoObjects) {
  const SceneError e = bad_text("[simulation]\nfps = 30\n");
  EXPECT_EQ(e.key(), "object");
  EXPECT_TRUE(has(e.what(), "scene has no [[object]]"));
  const SceneError t = bad_text("[object]\nname = \"a\"\n");
  EXPECT_EQ(t.loc().line, 1);
  EXPECT_EQ(t.key(), "object");
  EXPECT_TRUE(has(t.what(), "expected an array of tables ([[object]]), got table"));
}

TEST(SceneErrors, BadObjectName) {
  const SceneError e = bad_text("[[object]]\nname = \"my jelly\"\n");
  EXPECT_EQ(e.loc().line, 2);
  EXPECT_EQ(e.key(), "object[0].name");
  EXPECT_TRUE(has(e.what(), "must match [A-Za-z0-9_.-]+"));
}

TEST(SceneErrors, UnknownMaterialModel) {
  const SceneError e = bad_text(
      "[[object]]\nname = \"a\"\nshape = \"sphere\"\ncenter = [0.5, 0.5, 0.5]\nradius = 0.1\n"
      "[object.material]\nmodel = \"no_such_material\"\n");
  EXPECT_EQ(e.loc().line, 7);
  EXPECT_EQ(e.key(), "object[0].material.model");
  EXPECT_TRUE(has(e.what(), "must be one of fixed_corotated, ")) << e.what();
  EXPECT_TRUE(has(e.what(), "sand")) << e.what();
  EXPECT_TRUE(has(e.what(), "got \"no_such_material\"")) << e.what();
}

TEST(SceneErrors, ShapeMissingDimension) {
  const SceneError e = bad_text("[[object]]\nname = \"a\"\nshape = \"cylinder\"\n"
                                "center = [0.5, 0.5, 0.5]\nradius = 0.1\n");
  EXPECT_EQ(e.loc().line, 1);
  EXPECT_EQ(e.key(), "object[0].height");
  EXPECT_TRUE(has(e.what(), "missing required key"));
}

TEST(SceneErrors, ColorAndOpacityRanges) {
  const SceneError c = bad_text("[[object]]\nname = \"a\"\nshape = \"sphere\"\n"
                                "center = [0.5, 0.5, 0.5]\nradius = 0.1\ncolor = [1, 1.5, 0]\n");
  EXPECT_EQ(c.loc().line, 6);
  EXPECT_EQ(c.key(), "object[0].color");
  EXPECT_TRUE(has(c.what(), "every component must be in [0, 1], got 1.5"));
  const SceneError o = bad_text("[[object]]\nname = \"a\"\nshape = \"sphere\"\n"
                                "center = [0.5, 0.5, 0.5]\nradius = 0.1\nopacity = 1\n");
  EXPECT_EQ(o.loc().line, 6);
  EXPECT_EQ(o.key(), "object[0].opacity");
  EXPECT_TRUE(has(o.what(), "must be in (0, 1), got 1"));
}
