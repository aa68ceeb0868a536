// Input that is read but not (all) used gets a warning naming what and how many (issue 15): an OBJ
// vertex at 1e30 is dropped with its faces; MJCF attributes that change MuJoCo's physics but not
// ours (frictionloss, margin, solref, condim) and URDF <contact> and joint friction are listed with
// their element and count. An MJCF <keyframe> is the robot's initial state with `initial = "home"`;
// `info` counts a welded root alike in both formats and says which shapes collide.
// Needs solvers/rigid/ (CMake leaves this test out without it).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "assets/mesh.hpp"
#include "rigid/mjcf_loader.hpp"
#include "rigid/urdf_loader.hpp"
#include "support/scene_world.hpp"

namespace fs = std::filesystem;
using namespace splatsim;

namespace {

struct Cli {
  int exit_code = -1;
  std::string err, out;
};

class IgnoredInput : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("splatsim_ignored_" + std::to_string(::getpid()) + "_" +
                                        testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
  static std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  Cli run(const std::string& args) const {
    const std::string cmd = "cd '" + dir_.string() + "' && timeout 60 '" + SPLATSIM_EXE + "' " + args +
                            " > stdout.txt 2> stderr.txt";
    const int status = std::system(cmd.c_str());
    Cli r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.err = slurp(dir_ / "stderr.txt");
    r.out = slurp(dir_ / "stdout.txt");
    return r;
  }
  fs::path dir_;
};

bool has(const std::vector<std::string>& list, const std::string& s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

// A closed tetrahedron, and a fifth vertex at 1e30 used by two more faces.
const char* kFarObj =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1e30 0 0\n"
    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\nf 5 2 3\nf 5 3 4\n";

// Two hinges: j1 takes frictionloss 1.5 from the default class, j2 sets it to 0 (no effect) and
// a margin; the box geom's class gives solref and condim 4. Keyframe "home" sets both joints.
const char* kArm = R"(<mujoco model="arm">
  <default>
    <joint frictionloss="1.5" damping="0.1"/>
    <default class="soft"><geom solref="0.01 1" condim="4"/></default>
  </default>
  <worldbody>
    <body name="b1" pos="0 0 0.5">
      <joint name="j1" type="hinge" axis="0 0 1" range="-1 1"/>
      <geom type="capsule" size="0.03" fromto="0 0 0 0.3 0 0" condim="3"/>
      <body name="b2" pos="0.3 0 0">
        <joint name="j2" type="hinge" axis="0 1 0" frictionloss="0" margin="0.01"/>
        <geom class="soft" type="box" size="0.05 0.05 0.05" pos="0.1 0 0"/>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="rest"/>
    <key name="home" qpos="0.5 -0.25" qvel="1 0"/>
  </keyframe>
</mujoco>
)";

std::string arm_scene(const std::string& robot, const std::string& initial) {
  return "[simulation]\nduration = 0.05\nfps = 20\n[output]\nply = false\nhdf5 = false\n[[object]]\nname = \"arm\"\n"
         "solver = \"rigid\"\nrobot = \"" + robot + "\"\ngaussian_spacing = 0\n" + initial;
}

}  // namespace

TEST_F(IgnoredInput, ObjVertexAt1e30IsDroppedWithItsFacesAndCounted) {
  const std::string p = write("far.obj", kFarObj);
  const LoadedMesh lm = load_mesh(p);
  EXPECT_EQ(lm.report.far_vertices_removed, 1u);
  EXPECT_EQ(lm.report.far_faces_removed, 2u);
  EXPECT_EQ(lm.mesh.vertices.size(), 4u);
  EXPECT_EQ(lm.mesh.faces.size(), 4u);
  EXPECT_TRUE(lm.report.watertight);
  EXPECT_NEAR(mesh_volume(lm.mesh), 1.0 / 6.0, 1e-12);
  const Aabb b = mesh_bounds(lm.mesh);
  EXPECT_EQ(b.hi[0], 1.0);
  const std::string w = mesh_warning(lm.report, p);
  EXPECT_NE(w.find(p + ": 1 vertices with a coordinate beyond 1e6 m dropped"), std::string::npos) << w;
  EXPECT_NE(w.find("the 2 faces using them"), std::string::npos) << w;

  // `info` warns and reports it; a scene using the mesh warns at load.
  Cli r = run("info far.obj");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: far.obj: 1 vertices with a coordinate beyond 1e6 m"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("dropped: 1 vertices beyond 1e6 m and the 2 faces using them"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("faces: 4"), std::string::npos) << r.out;
  write("mesh.toml",
        "[simulation]\nduration = 0.05\nfps = 20\n[[object]]\nname = \"tet\"\nsolver = \"rigid\"\nshape = \"mesh\"\n"
        "file = \"far.obj\"\ncenter = [0, 0, 1]\nscale = 0.1\n[object.material]\ndensity = 500\n");
  r = run("plan mesh.toml");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("far.obj: 1 vertices with a coordinate beyond 1e6 m"), std::string::npos) << r.err;
  // Every vertex far: nothing is left, an error.
  write("all_far.obj", "v 1e30 0 0\nv 0 1e30 0\nv 0 0 1e30\nf 1 2 3\n");
  r = run("info all_far.obj");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("no faces left"), std::string::npos) << r.err;
}

TEST_F(IgnoredInput, MjcfPhysicsAttributesAreListedWithElementAndCount) {
  const std::string p = write("arm.xml", kArm);
  const rigid::MjcfLoadResult r = rigid::load_mjcf(p);
  for (const std::string& u : r.unsupported) std::printf("skipped: %s\n", u.c_str());
  EXPECT_TRUE(has(r.unsupported, "<joint frictionloss> (1 joint)"));  // j1 by its default; j2's 0 changes nothing
  EXPECT_TRUE(has(r.unsupported, "<joint margin> (1 joint)"));
  EXPECT_TRUE(has(r.unsupported, "<geom solref> (1 geom)"));
  EXPECT_TRUE(has(r.unsupported, "<geom condim> (1 geom)"));  // the capsule's condim 3 is what we model
  EXPECT_TRUE(has(r.unsupported, "keyframe/key qvel"));
  EXPECT_EQ(r.model.links[0].damping, 0.1);  // a used attribute of the same default is not listed
  ASSERT_EQ(r.keyframes.size(), 2u);
  EXPECT_EQ(r.keyframes[0].name, "rest");
  EXPECT_EQ(r.keyframes[0].qpos, (std::vector<double>{0, 0}));
  EXPECT_EQ(r.keyframes[1].qpos, (std::vector<double>{0.5, -0.25}));
  const Cli info = run("info arm.xml");
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("<joint frictionloss> (1 joint);"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("keyframes:  \"rest\" \"home\""), std::string::npos) << info.out;
  // A key whose qpos is not nq numbers is bad input naming the element and line, for a scene starting there.
  const std::string bad = write("bad.xml", std::string(kArm).replace(std::string(kArm).find("0.5 -0.25"), 9, "0.5"));
  EXPECT_EQ(rigid::load_mjcf(bad).keyframes[1].problem, bad + ": <key> (line 18): qpos has 1 numbers, the model's nq is 2");
  write("scene.toml", arm_scene("bad.xml", "initial = \"home\"\n"));
  const Cli k = run("plan scene.toml");
  EXPECT_EQ(k.exit_code, 2) << k.err;
  EXPECT_NE(k.err.find("object[0].initial: bad.xml: <key> (line 18): qpos has 1 numbers"), std::string::npos) << k.err;
}

TEST_F(IgnoredInput, UrdfContactAndJointFrictionAreListed) {
  const std::string p = write("two.urdf", R"(<robot name="two">
  <link name="base"><contact><lateral_friction value="0.8"/><rolling_friction value="0.01"/></contact>
    <inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm"><contact><lateral_friction value="0.5"/></contact>
    <inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/><dynamics damping="0.2" friction="0.5"/></joint>
</robot>
)");
  const rigid::UrdfLoadResult r = rigid::load_urdf(p);
  for (const std::string& u : r.unsupported) std::printf("skipped: %s\n", u.c_str());
  EXPECT_TRUE(has(r.unsupported, "<link contact> (2 links: lateral_friction rolling_friction)"));
  EXPECT_TRUE(has(r.unsupported, "<joint dynamics friction> (1 joint)"));
  write("scene.toml", arm_scene("two.urdf", ""));
  const Cli c = run("plan scene.toml");
  EXPECT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.err.find("skipped URDF elements and attributes: <joint dynamics friction> (1 joint), <link contact>"),
            std::string::npos)
      << c.err;
  // A keyframe name needs an MJCF file.
  write("scene.toml", arm_scene("two.urdf", "initial = \"home\"\n"));
  const Cli k = run("plan scene.toml");
  EXPECT_EQ(k.exit_code, 2) << k.err;
  EXPECT_NE(k.err.find("object[0].initial: a keyframe name needs an MJCF robot"), std::string::npos) << k.err;
}

TEST_F(IgnoredInput, MjcfKeyframeIsTheInitialState) {
  write("arm.xml", kArm);
  const std::string text = arm_scene((dir_ / "arm.xml").string(), "initial = \"home\"\n");
  test::SceneWorld w(text, (dir_ / "scene.toml").string());
  const StateFrame f = w.world->state(0);
  ASSERT_EQ(f.objects.size(), 1u);
  EXPECT_EQ(f.objects[0].qpos, (std::vector<double>{0.5, -0.25}));
  // Against the same start given joint by joint.
  test::SceneWorld by_joint(arm_scene((dir_ / "arm.xml").string(), "[object.initial]\nj1 = 0.5\nj2 = -0.25\n"),
                            (dir_ / "scene.toml").string());
  for (int k = 0; k < 20; ++k) {
    w.world->substep(1e-3);
    by_joint.world->substep(1e-3);
  }
  EXPECT_EQ(w.world->state(1).objects[0].qpos, by_joint.world->state(1).objects[0].qpos);
  EXPECT_NE(w.world->state(1).objects[0].qpos[1], -0.25);  // it moved (gravity on the hinge about y)

  // An unknown name lists the file's keys.
  write("scene.toml", arm_scene("arm.xml", "initial = \"away\"\n"));
  const Cli r = run("plan scene.toml");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("object[0].initial: no <keyframe><key name=\"away\">"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(it has \"rest\", \"home\")"), std::string::npos) << r.err;
}

// `info` counts a root welded to the world alike for MJCF (a body without joints) and URDF (the
// root link, merged into the world), and says which shapes collide and which are only drawn.
TEST_F(IgnoredInput, InfoCountsTheWeldedRootAlikeAndSaysWhatCollides) {
  write("pair.xml", R"(<mujoco model="pair"><worldbody>
  <body name="base" pos="0 0 0.1"><geom type="box" size="0.1 0.1 0.1" mass="2"/>
    <body name="link"><joint name="j" type="hinge" axis="0 0 1"/><geom type="sphere" size="0.05" mass="1"/>
      <geom type="sphere" size="0.05" mass="0" contype="0" conaffinity="0"/></body>
  </body></worldbody></mujoco>
)");
  const char* inertial = "<inertial><mass value=\"%s\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>";
  char base_in[256], link_in[256];
  std::snprintf(base_in, sizeof base_in, inertial, "2");
  std::snprintf(link_in, sizeof link_in, inertial, "1");
  write("pair.urdf", std::string("<robot name=\"pair\"><link name=\"base\">") + base_in +
                         "<collision><geometry><box size=\"0.2 0.2 0.2\"/></geometry></collision></link>"
                         "<link name=\"link\">" + link_in +
                         "<collision><geometry><sphere radius=\"0.05\"/></geometry></collision>"
                         "<visual><geometry><sphere radius=\"0.05\"/></geometry></visual></link>"
                         "<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"link\"/>"
                         "<axis xyz=\"0 0 1\"/></joint></robot>\n");
  for (const char* f : {"pair.xml", "pair.urdf"}) {
    const Cli r = run(std::string("info --json ") + f);
    ASSERT_EQ(r.exit_code, 0) << f << ": " << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["bodies"], 1) << f;
    EXPECT_EQ(j["welded"], nlohmann::json::array({"base"})) << f;
    EXPECT_DOUBLE_EQ(j["mass"].get<double>(), 1.0) << f;
    ASSERT_EQ(j["joints"].size(), 1u) << f;
    EXPECT_EQ(j["joints"][0]["name"], "j") << f;
    EXPECT_EQ(j["colliding_shapes"], nlohmann::json({{"box", 1}, {"sphere", 1}})) << f;
    EXPECT_EQ(j["visual_shapes"], nlohmann::json({{"sphere", 1}})) << f;
    const Cli t = run(std::string("info ") + f);
    EXPECT_NE(t.out.find("welded to the world (not counted above): base"), std::string::npos) << t.out;
    EXPECT_NE(t.out.find("colliding 1 box 1 sphere; visual only (never collide) 1 sphere"), std::string::npos) << t.out;
  }
}
