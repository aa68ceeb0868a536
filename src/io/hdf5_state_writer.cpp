#include "io/hdf5_state_writer.hpp"

#include <hdf5.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "common/errors.hpp"

namespace splatsim {

namespace fs = std::filesystem;

namespace {

// Internal: one failed HDF5 call, with what was being done and HDF5's own error stack.
class Hdf5Failure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

herr_t collect_error(unsigned, const H5E_error2_t* err, void* out) {
  auto* entries = static_cast<std::vector<std::string>*>(out);
  entries->push_back(std::string(err->func_name ? err->func_name : "?") + ": " +
                     (err->desc ? err->desc : "?"));
  return 0;
}

// Throws with `what` and HDF5's error stack: the API call that failed and the
// innermost reason (e.g. "H5Gcreate2: unable to create group; ...: name already exists").
[[noreturn]] void fail(const std::string& what) {
  std::vector<std::string> entries;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &entries);
  std::string text = what;
  if (!entries.empty()) {
    text += " (" + entries.front();
    if (entries.size() > 2) text += "; ...";
    if (entries.size() > 1) text += "; " + entries.back();
    text += ")";
  }
  throw Hdf5Failure(text);
}

void check(herr_t status, const std::string& what) {
  if (status < 0) fail(what);
}

// Turns off HDF5's printing of error stacks to stderr while alive (the stack goes into
// the exception message instead) and restores the previous handler afterwards.
class QuietHdf5Errors {
 public:
  QuietHdf5Errors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5Errors(const QuietHdf5Errors&) = delete;
  QuietHdf5Errors& operator=(const QuietHdf5Errors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Owns one HDF5 identifier; closes it on destruction (errors ignored there) or via
// close() (errors thrown, which matters for the file: H5Fclose flushes).
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer closer, const std::string& what) : id_(id), closer_(closer) {
    if (id_ < 0) fail(what);
  }
  ~Handle() {
    if (id_ >= 0) closer_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  void close(const std::string& what) {
    const hid_t id = std::exchange(id_, -1);
    check(closer_(id), what);
  }

 private:
  hid_t id_;
  Closer closer_;
};

void write_string_attribute(hid_t loc, const char* name, const std::string& value,
                            const std::string& where) {
  const std::string what = std::string("attribute ") + name + " of " + where;
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose, what + ": string type");
  check(H5Tset_size(type.get(), value.size() + 1), what + ": string size");
  check(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), what + ": string padding");
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), what + ": string charset");
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, what + ": dataspace");
  Handle attr(H5Acreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose, "creating " + what);
  check(H5Awrite(attr.get(), type.get(), value.c_str()), "writing " + what);
  attr.close("closing " + what);
}

// A dataset of rank dims.size() (rank 0: scalar) holding `data` (memory type mem_type),
// stored as file_type; with a "units" attribute when units is non-null.
void write_dataset(hid_t loc, const std::string& name, const std::vector<hsize_t>& dims,
                   hid_t file_type, hid_t mem_type, const void* data, const char* units,
                   const std::string& where) {
  const std::string what = "dataset " + where + name;
  Handle space(dims.empty() ? H5Screate(H5S_SCALAR)
                            : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
               H5Sclose, what + ": dataspace");
  Handle dset(H5Dcreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT,
                         H5P_DEFAULT),
              H5Dclose, "creating " + what);
  hsize_t elements = 1;
  for (hsize_t d : dims) elements *= d;
  if (elements > 0) {  // H5Dwrite wants a buffer even for nothing; skip empty writes
    check(H5Dwrite(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
          "writing " + what);
  }
  if (units) write_string_attribute(dset.get(), "units", units, where + name);
  dset.close("closing " + what);
}

void check_object(const ObjectState& obj, const std::string& path) {
  const std::string& n = obj.name;
  if (n.empty() || n == "." || n == ".." || n.find_first_of("/:") != std::string::npos) {
    throw std::runtime_error("cannot write " + path + ": object name '" + n +
                             "' is empty or contains '/' or ':'");
  }
  auto check_size = [&](const std::vector<double>& a, std::size_t per, const char* field) {
    if (a.size() != obj.count * per) {
      throw std::runtime_error("cannot write " + path + ": object '" + n + "' has count " +
                               std::to_string(obj.count) + " but " + field + " holds " +
                               std::to_string(a.size()) + " values (expected " +
                               std::to_string(obj.count * per) + ")");
    }
  };
  check_size(obj.x, 3, "x");
  check_size(obj.v, 3, "v");
  check_size(obj.F, 9, "F");
  for (const ObjectState::Scalar& sc : obj.scalars) check_size(sc.values, 1, sc.name.c_str());
}

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

// Shortest text that reads back as exactly the same double, independent of locale.
std::string format_double(double value) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), value);
  return std::string(buf, res.ptr);
}

void remove_quietly(const std::string& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

// Moves tmp over final_path; on failure removes tmp and throws.
void commit(const std::string& tmp, const std::string& final_path) {
  if (std::rename(tmp.c_str(), final_path.c_str()) != 0) {
    const std::error_code ec(errno, std::generic_category());
    remove_quietly(tmp);
    throw ResourceError("cannot write " + final_path + ": renaming " + tmp +
                             " failed: " + ec.message());
  }
}

}  // namespace

Hdf5StateWriter::Hdf5StateWriter(std::string out_dir) : out_dir_(std::move(out_dir)) {}

std::string Hdf5StateWriter::frame_file_name(int frame) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "state/frame_%05d.h5", frame);
  return buf;
}

void Hdf5StateWriter::write(const StateFrame& frame) {
  const std::string rel = frame_file_name(frame.frame);
  const std::string final_path = (fs::path(out_dir_) / rel).string();
  if (frame.frame < 0) {
    throw std::runtime_error("cannot write " + final_path + ": negative frame number " +
                             std::to_string(frame.frame));
  }
  for (const ObjectState& obj : frame.objects) check_object(obj, final_path);

  const fs::path state_dir = fs::path(out_dir_) / "state";
  std::error_code ec;
  fs::create_directories(state_dir, ec);
  if (ec) {
    throw ResourceError("cannot write " + final_path + ": cannot create directory " +
                             state_dir.string() + ": " + ec.message());
  }

  write_h5(frame, final_path);

  WrittenFrame entry;
  entry.frame = frame.frame;
  entry.time = frame.time;
  for (const ObjectState& obj : frame.objects) entry.objects.push_back({obj.name, obj.count});
  bool replaced = false;
  for (WrittenFrame& f : frames_) {
    if (f.frame == entry.frame) {
      f = entry;
      replaced = true;
    }
  }
  if (!replaced) frames_.push_back(std::move(entry));

  write_xdmf();
}

void Hdf5StateWriter::write_h5(const StateFrame& frame, const std::string& final_path) const {
  const std::string tmp = final_path + ".tmp";
  try {
    QuietHdf5Errors quiet;
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
                "creating file");
    const hid_t root = file.get();
    write_dataset(root, "time", {}, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &frame.time, "s", "/");
    write_dataset(root, "step", {}, H5T_STD_I64LE, H5T_NATIVE_INT64, &frame.step, nullptr, "/");
    write_dataset(root, "frame", {}, H5T_STD_I32LE, H5T_NATIVE_INT, &frame.frame, nullptr, "/");

    Handle objects(H5Gcreate2(root, "objects", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                   "creating group /objects");
    for (const ObjectState& obj : frame.objects) {
      const std::string where = "/objects/" + obj.name + "/";
      Handle group(H5Gcreate2(objects.get(), obj.name.c_str(), H5P_DEFAULT, H5P_DEFAULT,
                              H5P_DEFAULT),
                   H5Gclose, "creating group /objects/" + obj.name);
      write_string_attribute(group.get(), "solver", obj.solver, where);
      const hsize_t n = obj.count;
      std::vector<std::int64_t> ids(obj.count);
      for (std::size_t i = 0; i < obj.count; ++i) ids[i] = static_cast<std::int64_t>(i);
      write_dataset(group.get(), "x", {n, 3}, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, obj.x.data(),
                    "m", where);
      write_dataset(group.get(), "v", {n, 3}, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, obj.v.data(),
                    "m/s", where);
      write_dataset(group.get(), "F", {n, 3, 3}, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                    obj.F.data(), "1", where);
      write_dataset(group.get(), "connectivity", {n}, H5T_STD_I64LE, H5T_NATIVE_INT64,
                    ids.data(), nullptr, where);
      if (!obj.triangles.empty())  // a surface (cloth): its triangles as particle indices
        write_dataset(group.get(), "triangles", {obj.triangles.size() / 3, 3}, H5T_STD_I64LE, H5T_NATIVE_INT64,
                      obj.triangles.data(), nullptr, where);
      if (!obj.tets.empty())  // a tet mesh (soft body): 4 particle indices per tetrahedron
        write_dataset(group.get(), "tets", {obj.tets.size() / 4, 4}, H5T_STD_I64LE, H5T_NATIVE_INT64, obj.tets.data(),
                      nullptr, where);
      for (const ObjectState::Scalar& sc : obj.scalars)
        write_dataset(group.get(), sc.name.c_str(), {n}, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, sc.values.data(),
                      sc.unit.c_str(), where);
      if (!obj.body_names.empty()) {  // an articulation: which body each row is, and its joint state
        std::string names;
        for (const std::string& b : obj.body_names) names += (names.empty() ? "" : ",") + b;
        write_string_attribute(group.get(), "bodies", names, where);
        const hsize_t nq = obj.qpos.size(), nv = obj.qvel.size();
        write_dataset(group.get(), "qpos", {nq}, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, obj.qpos.data(), "rad|m", where);
        write_dataset(group.get(), "qvel", {nv}, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, obj.qvel.data(), "rad/s|m/s", where);
      }
      group.close("closing group /objects/" + obj.name);
    }
    objects.close("closing group /objects");
    file.close("closing file");
  } catch (const Hdf5Failure& e) {
    remove_quietly(tmp);
    throw ResourceError("HDF5 error writing " + final_path + ": " + e.what());
  } catch (...) {
    remove_quietly(tmp);
    throw;
  }
  commit(tmp, final_path);
}

void Hdf5StateWriter::write_xdmf() const {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    << "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">\n"
    << "  <Domain>\n"
    << "    <Grid Name=\"state\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const WrittenFrame& f : frames_) {
    const std::string file = frame_file_name(f.frame);  // state/frame_%05d.h5
    const std::string stem = file.substr(6, file.size() - 9);   // frame_%05d
    x << "      <Grid Name=\"" << stem << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "        <Time Value=\"" << format_double(f.time) << "\"/>\n";
    for (const WrittenObject& obj : f.objects) {
      if (obj.count == 0) continue;  // no points: nothing a reader could show
      const std::string n = std::to_string(obj.count);
      const std::string h5 = xml_escape(file + ":/objects/" + obj.name + "/");
      auto item = [&](const std::string& dims, const char* type, const char* field) {
        x << "            <DataItem Dimensions=\"" << dims << "\" NumberType=\"" << type
          << "\" Precision=\"8\" Format=\"HDF\">" << h5 << field << "</DataItem>\n";
      };
      x << "        <Grid Name=\"" << xml_escape(obj.name) << "\" GridType=\"Uniform\">\n"
        << "          <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
        << "\" NodesPerElement=\"1\">\n";
      // Explicit cell list: XDMF 2 readers default it, but ParaView's Xdmf3 readers
      // would otherwise make no cells, leaving the points invisible.
      item(n, "Int", "connectivity");
      x << "          </Topology>\n"
        << "          <Geometry GeometryType=\"XYZ\">\n";
      item(n + " 3", "Float", "x");
      x << "          </Geometry>\n"
        << "          <Attribute Name=\"v\" AttributeType=\"Vector\" Center=\"Node\">\n";
      item(n + " 3", "Float", "v");
      x << "          </Attribute>\n"
        << "          <Attribute Name=\"F\" AttributeType=\"Tensor\" Center=\"Node\">\n";
      item(n + " 3 3", "Float", "F");
      x << "          </Attribute>\n"
        << "        </Grid>\n";
    }
    x << "      </Grid>\n";
  }
  x << "    </Grid>\n"
    << "  </Domain>\n"
    << "</Xdmf>\n";

  const std::string final_path = (fs::path(out_dir_) / "state.xdmf").string();
  const std::string tmp = final_path + ".tmp";
  const std::string text = x.str();
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (out) out.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (out) out.close();
    if (!out) {
      const std::error_code why(errno, std::generic_category());
      remove_quietly(tmp);
      throw ResourceError("cannot write " + final_path + ": writing " + tmp + " failed: " + why.message());
    }
  }
  commit(tmp, final_path);
}

std::string Hdf5StateWriter::index() const {
  std::ostringstream o;
  o << std::setprecision(17);
  for (const WrittenFrame& f : frames_) {
    o << f.frame << ' ' << f.time << ' ' << f.objects.size();
    for (const WrittenObject& ob : f.objects) o << ' ' << ob.name << ' ' << ob.count;
    o << '\n';
  }
  return o.str();
}

void Hdf5StateWriter::restore_index(const std::string& text) {
  frames_.clear();
  std::istringstream in(text);
  WrittenFrame f;
  std::size_t n = 0;
  while (in >> f.frame >> f.time >> n) {
    f.objects.assign(n, WrittenObject{});
    for (WrittenObject& ob : f.objects) in >> ob.name >> ob.count;
    frames_.push_back(f);
  }
}

}  // namespace splatsim
