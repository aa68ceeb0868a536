// libFuzzer target for the 3DGS .ply reader (src/io/ply_gaussians.cpp).
//
// Each input is written to an in-memory file (memfd_create; a temporary file if that is not
// available) and read back through its /proc/self/fd path with read_gaussian_ply, the
// reader's only API. splatsim::InputError is the documented answer to a malformed file and
// is accepted. Everything else is a finding: a crash, an ASan/UBSan report, a leak, another
// exception (std::terminate aborts), a hang (libFuzzer -timeout) or a cloud that breaks its
// own invariants (checked below: __builtin_trap). Built by fuzz/CMakeLists.txt (the sanitize
// preset), run by scripts/fuzz.sh.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/errors.hpp"
#include "io/gaussian_cloud.hpp"
#include "io/ply_gaussians.hpp"

namespace {

// One file for the whole run, truncated and rewritten for every input.
struct InputFile {
  int fd = -1;
  std::string path;
  bool owned = false;  // path is a file of ours, to remove
  InputFile() {
#ifdef MFD_CLOEXEC
    fd = memfd_create("splatsim_ply_fuzz", MFD_CLOEXEC);
#endif
    if (fd >= 0) {
      path = "/proc/self/fd/" + std::to_string(fd);
      if (access(path.c_str(), R_OK) != 0) {  // no /proc: fall back to a real file
        close(fd);
        fd = -1;
      }
    }
    if (fd < 0) {  // a real temporary file, removed at exit
      const char* tmp = std::getenv("TMPDIR");
      std::string templ = std::string(tmp && *tmp ? tmp : "/tmp") + "/splatsim_ply_fuzz_XXXXXX";
      fd = mkstemp(templ.data());
      if (fd < 0) {
        std::perror("ply_reader_fuzz: cannot create the input file");
        std::abort();
      }
      path = templ;
      owned = true;
    }
  }
  ~InputFile() {
    if (owned) unlink(path.c_str());
  }
  void set(const std::uint8_t* data, std::size_t size) {
    if (ftruncate(fd, 0) != 0) std::abort();
    std::size_t done = 0;
    while (done < size) {
      const ssize_t w = pwrite(fd, data + done, size - done, off_t(done));
      if (w <= 0) std::abort();
      done += std::size_t(w);
    }
  }
};

void check(bool ok) {
  if (!ok) __builtin_trap();
}

// What read_gaussian_ply promises about a cloud it returns.
void check_invariants(const splatsim::GaussianCloud& c) {
  const std::size_t n = c.count;
  check(c.sh_degree >= 0 && c.sh_degree <= 3);
  check(c.xyz.size() == 3 * n);
  check(c.normal.size() == 3 * n);
  check(c.f_dc.size() == 3 * n);
  check(c.f_rest.size() == n * std::size_t(c.rest_per_gaussian()));
  check(c.opacity.size() == n);
  check(c.scale.size() == 3 * n);
  check(c.rot.size() == 4 * n);
  for (const auto& e : c.extras) check(!e.name.empty() && e.values.size() == n);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static InputFile file;
  file.set(data, size);
  try {
    const splatsim::GaussianCloud c = splatsim::read_gaussian_ply(file.path);
    check_invariants(c);
  } catch (const splatsim::InputError&) {
    // a malformed file, reported as documented
  }
  return 0;
}
