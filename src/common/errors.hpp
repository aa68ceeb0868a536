#pragma once
// The two failure kinds a user sees, each with its exit code (see README: exit codes).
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

}  // namespace splatsim
