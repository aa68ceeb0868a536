#pragma once
// Memory free on the device this build runs on, for the plan's memory check (src/plan/memory.hpp):
// CUDA and HIP ask their runtime (cudaMemGetInfo, hipMemGetInfo); host backends (OpenMP, Serial)
// read /proc/meminfo's MemAvailable, lowered to what a cgroup memory limit leaves (containers).
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>

#include "backends/exec_space.hpp"

#if defined(SPLATSIM_BACKEND_CUDA)
#include <cuda_runtime_api.h>
#elif defined(SPLATSIM_BACKEND_HIP)
#include <hip/hip_runtime_api.h>
#endif

namespace splatsim {

struct DeviceMemory {
  bool known = false;      // false: nothing could be read (no check is made)
  std::size_t free = 0;    // bytes
  std::size_t total = 0;   // bytes
  std::string source;      // where the numbers come from, e.g. "MemAvailable (/proc/meminfo)"
};

namespace device_memory_detail {
// The first number in a file (cgroup files hold one; "max" means no limit): false when absent.
inline bool read_number(const char* path, std::uint64_t& out) {
  std::ifstream in(path);
  std::string word;
  if (!(in >> word) || word.empty() || word[0] < '0' || word[0] > '9') return false;
  std::istringstream s(word);
  return static_cast<bool>(s >> out);
}

inline DeviceMemory host_memory() {
  DeviceMemory m;
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  std::uint64_t value = 0;
  while (in >> key >> value) {
    std::getline(in, unit);
    if (key == "MemTotal:") m.total = static_cast<std::size_t>(value) * 1024;
    if (key == "MemAvailable:") {
      m.free = static_cast<std::size_t>(value) * 1024;
      m.known = true;
      m.source = "MemAvailable (/proc/meminfo)";
    }
  }
  // A container's memory limit (cgroup v2, else v1) caps what the process can have.
  std::uint64_t limit = 0, used = 0;
  if ((read_number("/sys/fs/cgroup/memory.max", limit) && read_number("/sys/fs/cgroup/memory.current", used)) ||
      (read_number("/sys/fs/cgroup/memory/memory.limit_in_bytes", limit) &&
       read_number("/sys/fs/cgroup/memory/memory.usage_in_bytes", used))) {
    const std::uint64_t left = limit > used ? limit - used : 0;
    if (m.known && left < m.free) {
      m.free = static_cast<std::size_t>(left);
      m.source = "the cgroup memory limit";
    }
  }
  return m;
}
}  // namespace device_memory_detail

inline DeviceMemory device_memory() {
#if defined(SPLATSIM_BACKEND_CUDA)
  DeviceMemory m;
  std::size_t free = 0, total = 0;
  if (cudaMemGetInfo(&free, &total) == cudaSuccess) m = DeviceMemory{true, free, total, "cudaMemGetInfo"};
  return m;
#elif defined(SPLATSIM_BACKEND_HIP)
  DeviceMemory m;
  std::size_t free = 0, total = 0;
  if (hipMemGetInfo(&free, &total) == hipSuccess) m = DeviceMemory{true, free, total, "hipMemGetInfo"};
  return m;
#else
  return device_memory_detail::host_memory();
#endif
}

}  // namespace splatsim
