#pragma once
// The failure kinds a user sees, each with its exit code (see README: exit codes).
#include <new>
#include <stdexcept>
#include <string>

namespace splatsim {

// Bad input: malformed or out-of-range scene, missing or corrupt asset. Exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The simulation produced NaN/Inf or left its bounds. Exit code 3.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The machine could not do what valid input asks: a file or folder that cannot be written (disk
// full, a path through a regular file, no permission; the message names the path), an HDF5 write
// error, memory that cannot be allocated (the message says what and how much, where known), or a
// plan needing more device memory than is free. Exit code 4.
class ResourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An allocation that failed outside our own checks: std::bad_alloc (Kokkos' host and device
// allocation failures derive from it) or the std::runtime_error Kokkos rethrows it as, which
// names the View's label and the size ("Kokkos failed to allocate memory for label ...").
inline bool is_allocation_failure(const std::exception& e) {
  if (dynamic_cast<const std::bad_alloc*>(&e)) return true;
  return std::string(e.what()).rfind("Kokkos failed to allocate memory", 0) == 0;
}

// "out of memory: " and the failure's first line (Kokkos appends a traceback note after it).
inline std::string allocation_failure_message(const std::exception& e) {
  const std::string what = e.what();
  return "out of memory: " + what.substr(0, what.find('\n'));
}

// SIGINT or SIGTERM arrived: the run finished its frame, wrote a checkpoint and summary.json
// ("interrupted") and stopped. Exit code 128 + the signal (130, 143), as shells report it.
class Interrupted : public std::runtime_error {
 public:
  Interrupted(int signal, const std::string& what) : std::runtime_error(what), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr int kExitNumerical = 3;
constexpr int kExitResource = 4;

}  // namespace splatsim
