// Hdf5StateWriter: frames read back bit-exactly with the HDF5 C API, the XDMF index
// lists every written frame, and failures leave neither partial nor temp files.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/hdf5_state_writer.hpp"

namespace fs = std::filesystem;
using splatsim::Hdf5StateWriter;
using splatsim::ObjectState;
using splatsim::StateFrame;

namespace {

class Hdf5StateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("splatsim_h5_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    if (fs::exists(dir_ / "state")) {
      fs::permissions(dir_ / "state", fs::perms::owner_all, fs::perm_options::add, ec);
    }
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

// Values that are not exactly representable in decimal, so any text round trip or
// float conversion would show.
ObjectState make_object(const std::string& name, const std::string& solver, std::size_t n,
                        double seed) {
  ObjectState o;
  o.name = name;
  o.solver = solver;
  o.count = n;
  for (std::size_t i = 0; i < n * 3; ++i) {
    o.x.push_back(seed + 0.1 * static_cast<double>(i) + 1.0 / 3.0);
    o.v.push_back(-seed * 1e-7 * static_cast<double>(i + 1) - 2.0 / 7.0);
  }
  for (std::size_t i = 0; i < n * 9; ++i) {
    o.F.push_back((i % 4 == 0 ? 1.0 : 0.0) + seed * 1e-3 + static_cast<double>(i) / 11.0);
  }
  return o;
}

StateFrame make_frame(int frame, double time, std::int64_t step, double seed) {
  StateFrame f;
  f.frame = frame;
  f.time = time;
  f.step = step;
  f.objects.push_back(make_object("jelly", "mpm_neohookean", 3, seed));
  f.objects.push_back(make_object("sand", "mpm_drucker_prager", 2, seed + 10.0));
  return f;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<fs::path> files_under(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) out.push_back(e.path());
  return out;
}

int count_tmp_files(const fs::path& dir) {
  int n = 0;
  for (const auto& p : files_under(dir)) n += p.extension() == ".tmp" ? 1 : 0;
  return n;
}

// --- small HDF5 C API readers (throw on failure so a test fails loudly) ---

struct H5File {
  explicit H5File(const fs::path& p) : id(H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {
    if (id < 0) throw std::runtime_error("cannot open " + p.string());
  }
  ~H5File() { H5Fclose(id); }
  hid_t id;
};

struct Array {
  std::vector<hsize_t> dims;
  std::vector<double> values;
};

Array read_doubles(hid_t file, const std::string& path) {
  const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (d < 0) throw std::runtime_error("no dataset " + path);
  const hid_t s = H5Dget_space(d);
  Array a;
  a.dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s)));
  H5Sget_simple_extent_dims(s, a.dims.data(), nullptr);
  a.values.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  const hid_t t = H5Dget_type(d);
  const bool is_f64 = H5Tget_class(t) == H5T_FLOAT && H5Tget_size(t) == 8;
  H5Tclose(t);
  if (!is_f64) throw std::runtime_error(path + " is not a 64-bit float dataset");
  if (!a.values.empty() &&
      H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.values.data()) < 0) {
    throw std::runtime_error("cannot read " + path);
  }
  H5Sclose(s);
  H5Dclose(d);
  return a;
}

struct Ints {
  std::vector<hsize_t> dims;
  std::vector<std::int64_t> values;
};

Ints read_int64s(hid_t file, const std::string& path) {
  const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (d < 0) throw std::runtime_error("no dataset " + path);
  const hid_t s = H5Dget_space(d);
  Ints a;
  a.dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s)));
  H5Sget_simple_extent_dims(s, a.dims.data(), nullptr);
  a.values.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  const hid_t t = H5Dget_type(d);
  const bool is_i64 = H5Tget_class(t) == H5T_INTEGER && H5Tget_size(t) == 8;
  H5Tclose(t);
  if (!is_i64) throw std::runtime_error(path + " is not a 64-bit integer dataset");
  if (!a.values.empty() &&
      H5Dread(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.values.data()) < 0) {
    throw std::runtime_error("cannot read " + path);
  }
  H5Sclose(s);
  H5Dclose(d);
  return a;
}

template <class T>
T read_scalar(hid_t file, const std::string& path, hid_t mem_type, H5T_class_t cls,
              std::size_t bytes) {
  const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (d < 0) throw std::runtime_error("no dataset " + path);
  const hid_t s = H5Dget_space(d);
  const bool scalar = H5Sget_simple_extent_type(s) == H5S_SCALAR;
  const hid_t t = H5Dget_type(d);
  const bool type_ok = H5Tget_class(t) == cls && H5Tget_size(t) == bytes;
  H5Tclose(t);
  H5Sclose(s);
  if (!scalar || !type_ok) throw std::runtime_error(path + " has the wrong shape or type");
  T value{};
  if (H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value) < 0) {
    throw std::runtime_error("cannot read " + path);
  }
  H5Dclose(d);
  return value;
}

std::string read_string_attr(hid_t file, const std::string& obj_path, const std::string& name) {
  const hid_t a = H5Aopen_by_name(file, obj_path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) throw std::runtime_error("no attribute " + name + " on " + obj_path);
  const hid_t t = H5Aget_type(a);
  if (H5Tget_class(t) != H5T_STRING || H5Tis_variable_str(t) > 0) {
    throw std::runtime_error(name + " on " + obj_path + " is not a fixed-length string");
  }
  std::vector<char> buf(H5Tget_size(t) + 1, '\0');
  if (H5Aread(a, t, buf.data()) < 0) throw std::runtime_error("cannot read " + name);
  H5Tclose(t);
  H5Aclose(a);
  return std::string(buf.data());
}

hsize_t group_size(hid_t file, const std::string& path) {
  H5G_info_t info;
  if (H5Gget_info_by_name(file, path.c_str(), &info, H5P_DEFAULT) < 0) {
    throw std::runtime_error("no group " + path);
  }
  return info.nlinks;
}

void expect_frame_matches(const fs::path& file, const StateFrame& f) {
  SCOPED_TRACE(file.string());
  H5File h(file);
  EXPECT_EQ(read_scalar<double>(h.id, "/time", H5T_NATIVE_DOUBLE, H5T_FLOAT, 8), f.time);
  EXPECT_EQ(read_scalar<std::int64_t>(h.id, "/step", H5T_NATIVE_INT64, H5T_INTEGER, 8), f.step);
  EXPECT_EQ(read_scalar<int>(h.id, "/frame", H5T_NATIVE_INT, H5T_INTEGER, 4), f.frame);
  EXPECT_EQ(read_string_attr(h.id, "/time", "units"), "s");
  ASSERT_EQ(group_size(h.id, "/objects"), f.objects.size());
  for (const ObjectState& o : f.objects) {
    SCOPED_TRACE(o.name);
    const std::string g = "/objects/" + o.name;
    EXPECT_EQ(read_string_attr(h.id, g, "solver"), o.solver);
    EXPECT_EQ(group_size(h.id, g), 4u);  // x, v, F, connectivity and nothing else
    const Array x = read_doubles(h.id, g + "/x");
    const Array v = read_doubles(h.id, g + "/v");
    const Array F = read_doubles(h.id, g + "/F");
    EXPECT_EQ(x.dims, (std::vector<hsize_t>{o.count, 3}));
    EXPECT_EQ(v.dims, (std::vector<hsize_t>{o.count, 3}));
    EXPECT_EQ(F.dims, (std::vector<hsize_t>{o.count, 3, 3}));
    EXPECT_EQ(x.values, o.x);  // bit-exact: same doubles, same row-major order
    EXPECT_EQ(v.values, o.v);
    EXPECT_EQ(F.values, o.F);
    EXPECT_EQ(read_string_attr(h.id, g + "/x", "units"), "m");
    EXPECT_EQ(read_string_attr(h.id, g + "/v", "units"), "m/s");
    EXPECT_EQ(read_string_attr(h.id, g + "/F", "units"), "1");
    const Ints ids = read_int64s(h.id, g + "/connectivity");
    EXPECT_EQ(ids.dims, (std::vector<hsize_t>{o.count}));
    std::vector<std::int64_t> expected_ids(o.count);
    for (std::size_t i = 0; i < o.count; ++i) expected_ids[i] = static_cast<std::int64_t>(i);
    EXPECT_EQ(ids.values, expected_ids);
  }
}

std::vector<std::string> all_matches(const std::string& text, const std::string& pattern) {
  std::vector<std::string> out;
  const std::regex re(pattern);
  for (std::sregex_iterator it(text.begin(), text.end(), re), end; it != end; ++it) {
    out.push_back((*it)[1].str());
  }
  return out;
}

// Minimal well-formedness check: every element opened is closed, in order.
bool tags_balanced(const std::string& xml) {
  const std::regex tag(R"(<(/?)([A-Za-z][A-Za-z0-9:]*)[^<>]*?(/?)>)");
  std::vector<std::string> stack;
  for (std::sregex_iterator it(xml.begin(), xml.end(), tag), end; it != end; ++it) {
    const bool closing = (*it)[1].length() > 0;
    const bool empty = (*it)[3].length() > 0;
    const std::string name = (*it)[2].str();
    if (closing) {
      if (stack.empty() || stack.back() != name) return false;
      stack.pop_back();
    } else if (!empty) {
      stack.push_back(name);
    }
  }
  return stack.empty();
}

}  // namespace

TEST_F(Hdf5StateTest, TwoFramesReadBackExactly) {
  const StateFrame f0 = make_frame(0, 0.0, 0, 1.0);
  const StateFrame f1 = make_frame(1, 1.0 / 60.0, 40, 2.0);
  Hdf5StateWriter writer(dir_.string());
  writer.write(f0);
  writer.write(f1);

  ASSERT_TRUE(fs::is_regular_file(dir_ / "state/frame_00000.h5"));
  ASSERT_TRUE(fs::is_regular_file(dir_ / "state/frame_00001.h5"));
  expect_frame_matches(dir_ / "state/frame_00000.h5", f0);
  expect_frame_matches(dir_ / "state/frame_00001.h5", f1);
  EXPECT_EQ(count_tmp_files(dir_), 0);
  // Exactly the two frames and the index, nothing else.
  EXPECT_EQ(files_under(dir_).size(), 4u);  // state/, 2 x .h5, state.xdmf
}

TEST_F(Hdf5StateTest, XdmfListsEveryFrameAsTimeSeries) {
  Hdf5StateWriter writer(dir_.string());
  writer.write(make_frame(0, 0.0, 0, 1.0));
  writer.write(make_frame(1, 1.0 / 60.0, 40, 2.0));

  const std::string xml = read_text(dir_ / "state.xdmf");
  ASSERT_FALSE(xml.empty());
  EXPECT_TRUE(tags_balanced(xml)) << xml;
  EXPECT_NE(xml.find("<Xdmf"), std::string::npos);
  EXPECT_EQ(all_matches(xml, R"re(CollectionType="(Temporal)")re").size(), 1u);
  // One spatial collection per frame, one uniform grid per object per frame.
  EXPECT_EQ(all_matches(xml, R"re(<Grid Name="(frame_\d+)" GridType="Collection" CollectionType="Spatial")re"),
            (std::vector<std::string>{"frame_00000", "frame_00001"}));
  EXPECT_EQ(all_matches(xml, R"re(<Grid Name="([^"]+)" GridType="Uniform")re"),
            (std::vector<std::string>{"jelly", "sand", "jelly", "sand"}));

  const auto times = all_matches(xml, R"re(<Time Value="([^"]+)")re");
  ASSERT_EQ(times.size(), 2u);
  EXPECT_EQ(std::strtod(times[0].c_str(), nullptr), 0.0);
  EXPECT_EQ(std::strtod(times[1].c_str(), nullptr), 1.0 / 60.0);  // round-trips exactly

  EXPECT_EQ(all_matches(xml, R"re(TopologyType="(Polyvertex)")re").size(), 4u);
  EXPECT_EQ(all_matches(xml, R"re(NumberOfElements="(\d+)")re"),
            (std::vector<std::string>{"3", "2", "3", "2"}));
  EXPECT_EQ(all_matches(xml, R"re(<Geometry GeometryType="(XYZ)")re").size(), 4u);
  EXPECT_EQ(all_matches(xml, R"re(<Attribute Name="v" AttributeType="(Vector)" Center="Node")re").size(), 4u);
  EXPECT_EQ(all_matches(xml, R"re(<Attribute Name="F" AttributeType="(Tensor)" Center="Node")re").size(), 4u);

  // Per object: connectivity (N int64), x (N 3), v (N 3), F (N 3 3), in that order.
  std::vector<std::string> paths, dims, types;
  for (const char* frame : {"00000", "00001"}) {
    for (const auto& [obj, n] : {std::pair<const char*, const char*>{"jelly", "3"}, {"sand", "2"}}) {
      const std::string base = std::string("state/frame_") + frame + ".h5:/objects/" + obj + "/";
      for (const char* field : {"connectivity", "x", "v", "F"}) paths.push_back(base + field);
      dims.insert(dims.end(), {n, std::string(n) + " 3", std::string(n) + " 3",
                               std::string(n) + " 3 3"});
      types.insert(types.end(), {"Int", "Float", "Float", "Float"});
    }
  }
  EXPECT_EQ(all_matches(xml, R"re(Format="HDF">([^<]+)</DataItem>)re"), paths);
  EXPECT_EQ(all_matches(xml, R"re(<DataItem Dimensions="([\d ]+)")re"), dims);
  EXPECT_EQ(all_matches(xml, R"re(NumberType="(\w+)" Precision="8")re"), types);
  EXPECT_EQ(count_tmp_files(dir_), 0);
}

TEST_F(Hdf5StateTest, RewritingAFrameReplacesItsEntry) {
  Hdf5StateWriter writer(dir_.string());
  writer.write(make_frame(0, 0.0, 0, 1.0));
  const StateFrame again = make_frame(0, 0.0, 0, 5.0);
  writer.write(again);
  expect_frame_matches(dir_ / "state/frame_00000.h5", again);
  const std::string xml = read_text(dir_ / "state.xdmf");
  EXPECT_EQ(all_matches(xml, R"re(<Time Value="([^"]+)")re").size(), 1u);
}

TEST_F(Hdf5StateTest, EmptyObjectsAndNoObjects) {
  StateFrame empty_obj;
  empty_obj.frame = 3;
  empty_obj.time = 0.125;
  empty_obj.step = 7;
  empty_obj.objects.push_back(make_object("ghost", "mpm_fluid", 0, 0.0));
  empty_obj.objects.push_back(make_object("jelly", "mpm_neohookean", 1, 4.0));
  StateFrame none;
  none.frame = 4;
  none.time = 0.25;
  none.step = 9;

  Hdf5StateWriter writer(dir_.string());
  writer.write(empty_obj);
  writer.write(none);
  expect_frame_matches(dir_ / "state/frame_00003.h5", empty_obj);  // ghost: 0x3, 0x3x3
  expect_frame_matches(dir_ / "state/frame_00004.h5", none);       // empty /objects

  const std::string xml = read_text(dir_ / "state.xdmf");
  EXPECT_TRUE(tags_balanced(xml)) << xml;
  const auto times = all_matches(xml, R"re(<Time Value="([^"]+)")re");
  ASSERT_EQ(times.size(), 2u);
  EXPECT_EQ(std::strtod(times[0].c_str(), nullptr), 0.125);
  EXPECT_EQ(std::strtod(times[1].c_str(), nullptr), 0.25);
  // The particle-less object has no grid (nothing to draw); the other one does.
  EXPECT_EQ(all_matches(xml, R"re(<Grid Name="([^"]+)" GridType="Uniform")re"),
            (std::vector<std::string>{"jelly"}));
  EXPECT_EQ(all_matches(xml, R"re(NumberOfElements="(\d+)")re"), (std::vector<std::string>{"1"}));
  EXPECT_EQ(count_tmp_files(dir_), 0);
}

TEST_F(Hdf5StateTest, UncreatableDirectoryThrowsAndWritesNothing) {
  // A regular file where the state directory should go: fails even for root.
  { std::ofstream(dir_ / "state") << "not a directory"; }
  Hdf5StateWriter writer(dir_.string());
  try {
    writer.write(make_frame(0, 0.0, 0, 1.0));
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("frame_00000.h5"), std::string::npos) << e.what();
  }
  EXPECT_EQ(files_under(dir_).size(), 1u);  // only the blocking file
  EXPECT_FALSE(fs::exists(dir_ / "state.xdmf"));

  // And an output directory below a regular file.
  Hdf5StateWriter below((dir_ / "state" / "run").string());
  EXPECT_THROW(below.write(make_frame(0, 0.0, 0, 1.0)), std::runtime_error);
  EXPECT_EQ(files_under(dir_).size(), 1u);
}

TEST_F(Hdf5StateTest, FrameFileThatCannotBeCreatedThrowsAndWritesNothing) {
  // The state directory exists but the frame's file cannot be created in it. A non-empty
  // directory where the temporary file goes makes H5Fcreate fail for root too (the README's
  // test command runs as root, which ignores permission bits); a read-only directory is tried
  // as well when not root.
  fs::create_directories(dir_ / "state" / "frame_00000.h5.tmp" / "blocker");
  Hdf5StateWriter writer(dir_.string());
  try {
    writer.write(make_frame(0, 0.0, 0, 1.0));
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("frame_00000.h5"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "state" / "frame_00000.h5"));
  EXPECT_TRUE(fs::is_directory(dir_ / "state" / "frame_00000.h5.tmp" / "blocker"));  // not removed
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_ / "state"), fs::directory_iterator()), 1);
  EXPECT_FALSE(fs::exists(dir_ / "state.xdmf"));
  if (::geteuid() == 0) return;
  fs::remove_all(dir_ / "state");
  fs::create_directories(dir_ / "state");
  fs::permissions(dir_ / "state", fs::perms::owner_read | fs::perms::owner_exec);
  Hdf5StateWriter readonly(dir_.string());
  EXPECT_THROW(readonly.write(make_frame(0, 0.0, 0, 1.0)), std::runtime_error);
  EXPECT_TRUE(fs::is_empty(dir_ / "state"));
  EXPECT_FALSE(fs::exists(dir_ / "state.xdmf"));
}

TEST_F(Hdf5StateTest, Hdf5FailureRemovesTempAndKeepsEarlierFrames) {
  Hdf5StateWriter writer(dir_.string());
  const StateFrame good = make_frame(0, 0.0, 0, 1.0);
  writer.write(good);
  const std::string xml_before = read_text(dir_ / "state.xdmf");

  // Two objects of the same name: HDF5 refuses the second group mid-file.
  StateFrame bad = make_frame(1, 0.5, 10, 2.0);
  bad.objects[1].name = bad.objects[0].name;
  try {
    writer.write(bad);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("frame_00001.h5"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "state/frame_00001.h5"));
  EXPECT_EQ(count_tmp_files(dir_), 0);
  expect_frame_matches(dir_ / "state/frame_00000.h5", good);
  EXPECT_EQ(read_text(dir_ / "state.xdmf"), xml_before);

  // The writer carries on: the next good frame joins the series.
  writer.write(make_frame(2, 1.0, 20, 3.0));
  const auto times = all_matches(read_text(dir_ / "state.xdmf"), R"re(<Time Value="([^"]+)")re");
  EXPECT_EQ(times, (std::vector<std::string>{"0", "1"}));
}

TEST_F(Hdf5StateTest, RenameFailureRemovesTemp) {
  // A directory occupying the final name makes the rename fail after a complete write.
  fs::create_directories(dir_ / "state/frame_00002.h5/blocker");
  Hdf5StateWriter writer(dir_.string());
  EXPECT_THROW(writer.write(make_frame(2, 0.0, 0, 1.0)), std::runtime_error);
  EXPECT_EQ(count_tmp_files(dir_), 0);
  EXPECT_TRUE(fs::is_directory(dir_ / "state/frame_00002.h5"));
  EXPECT_FALSE(fs::exists(dir_ / "state.xdmf"));
}

TEST_F(Hdf5StateTest, InconsistentSizesAndNamesThrowBeforeWriting) {
  Hdf5StateWriter writer(dir_.string());
  StateFrame f = make_frame(0, 0.0, 0, 1.0);
  f.objects[0].F.pop_back();
  EXPECT_THROW(writer.write(f), std::runtime_error);
  StateFrame g = make_frame(0, 0.0, 0, 1.0);
  g.objects[0].name = "a/b";
  EXPECT_THROW(writer.write(g), std::runtime_error);
  StateFrame h = make_frame(-1, 0.0, 0, 1.0);
  EXPECT_THROW(writer.write(h), std::runtime_error);
  EXPECT_TRUE(files_under(dir_).empty());
}

TEST_F(Hdf5StateTest, ArticulationJointStateAndBodyNames) {
  StateFrame f;
  f.frame = 3;
  f.time = 0.1;
  ObjectState o;
  o.name = "arm";
  o.solver = "rigid";
  o.count = 2;
  o.x = {0, 0, 0.1, 0.2, 0, 0.4};
  o.v = {0, 0, 0, 0.5, 0, 0};
  o.F = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, -1, 0, 1, 0, 0, 0, 0, 1};
  o.body_names = {"base", "link_1"};
  o.qpos = {0.25};
  o.qvel = {-1.5};
  f.objects.push_back(o);
  Hdf5StateWriter(dir_.string()).write(f);
  H5File h(dir_ / "state/frame_00003.h5");
  EXPECT_EQ(read_string_attr(h.id, "/objects/arm", "bodies"), "base,link_1");
  const Array q = read_doubles(h.id, "/objects/arm/qpos"), v = read_doubles(h.id, "/objects/arm/qvel");
  ASSERT_EQ(q.values.size(), 1u);
  EXPECT_EQ(q.values[0], 0.25);
  EXPECT_EQ(v.values[0], -1.5);
  EXPECT_EQ(read_doubles(h.id, "/objects/arm/F").values, o.F);
}
