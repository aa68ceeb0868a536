#pragma once
// What every libFuzzer target here shares: a private temporary folder for the input files (the
// loaders read paths, and find included files and meshes next to the input), and the rule for
// answers. splatsim::InputError (SceneError included) is the documented answer to malformed
// input and is accepted; anything else escaping a loader is a finding (std::terminate aborts),
// as are crashes, sanitizer reports, leaks, hangs (-timeout) and broken invariants (expect()).
#include <sys/stat.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace splatsim_fuzz {

inline void expect(bool ok) {
  if (!ok) __builtin_trap();
}

// A folder under $TMPDIR made once per process and removed at exit (files first).
class WorkDir {
 public:
  WorkDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string templ = std::string(tmp && *tmp ? tmp : "/tmp") + "/splatsim_fuzz_XXXXXX";
    if (!mkdtemp(templ.data())) {
      std::perror("splatsim fuzz: cannot create a temporary folder");
      std::abort();
    }
    dir_ = templ;
  }
  ~WorkDir() {
    const std::string cmd = "rm -rf '" + dir_ + "'";
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "splatsim fuzz: could not remove %s\n", dir_.c_str());
  }
  const std::string& dir() const { return dir_; }
  // Writes `size` bytes as dir/name (creating the sub-folder of a "sub/name") and returns the path.
  std::string write(const std::string& name, const void* data, std::size_t size) const {
    const std::string path = dir_ + "/" + name;
    const std::size_t slash = name.rfind('/');
    if (slash != std::string::npos) mkdir((dir_ + "/" + name.substr(0, slash)).c_str(), 0700);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(static_cast<const char*>(data), std::streamsize(size));
    out.close();
    if (!out) std::abort();
    return path;
  }
  std::string write(const std::string& name, const std::string& text) const {
    return write(name, text.data(), text.size());
  }

 private:
  std::string dir_;
};

// A closed unit tetrahedron as OBJ text: a mesh the robot files can reference without the cost
// of the real meshes.
inline const char* tetrahedron_obj() {
  return "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
}

// The same tetrahedron as ASCII STL.
inline const char* tetrahedron_stl() {
  return "solid t\n"
         "facet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 0.1 0\nvertex 0.1 0 0\nendloop\nendfacet\n"
         "facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0 0.1\nendloop\nendfacet\n"
         "facet normal -1 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 0.1\nvertex 0 0.1 0\nendloop\nendfacet\n"
         "facet normal 1 1 1\nouter loop\nvertex 0.1 0 0\nvertex 0 0.1 0\nvertex 0 0 0.1\nendloop\nendfacet\n"
         "endsolid t\n";
}

}  // namespace splatsim_fuzz
