#include "io/atomic_file.hpp"

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <system_error>

#include "common/errors.hpp"

namespace splatsim {

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << content;
    out.flush();
    if (!out) {
      const std::error_code why(errno, std::generic_category());
      std::remove(tmp.c_str());
      throw ResourceError("cannot write " + path + ": writing " + tmp + " failed: " + why.message());
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::error_code why(errno, std::generic_category());
    std::remove(tmp.c_str());
    throw ResourceError("cannot write " + path + ": renaming " + tmp + " failed: " + why.message());
  }
}

}  // namespace splatsim
