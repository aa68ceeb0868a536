#pragma once
// Checkpoints for resuming a run (`splatsim run --resume`): every solver and coupler lists its
// state once, in its checkpoint(Checkpoint&), and the same call writes it (saving) or reads it
// back (loading), so the two can never disagree on what is saved.
//
//   void MySolver::checkpoint(Checkpoint& c) {
//     c.view("x", particles_.x);      // a device View, copied through the host, bit for bit
//     c.vector("contacts", contacts_); // a std::vector of trivially copyable values
//     c.value("max_v2", max_v2_);     // one trivially copyable value
//   }
//
// The file is a list of named records (name, extents, raw bytes); names are prefixed by the
// scope (scope("mpm") while the World calls the MPM solver). Loading checks that every record
// exists with the extents the live object has (a View not yet allocated is allocated with the
// saved extents), and throws CheckpointError naming the record otherwise. Files are written to
// <path>.tmp and renamed, so a crash never leaves half a checkpoint.
#include <cstdint>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "backends/kokkos_compat.hpp"

namespace splatsim {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Checkpoint {
 public:
  static Checkpoint for_saving();
  static Checkpoint load(const std::string& path);  // throws CheckpointError
  void save(const std::string& path) const;        // atomic (tmp + rename); throws ResourceError

  bool loading() const { return loading_; }
  // Names given inside are prefixed by "<name>/" until the returned guard goes.
  struct Scope {
    Checkpoint* c;
    std::size_t keep;
    ~Scope() { c->prefix_.resize(keep); }
  };
  Scope scope(const std::string& name) {
    Scope s{this, prefix_.size()};
    prefix_ += name + "/";
    return s;
  }

  template <class T>
  void value(const std::string& name, T& v) {
    static_assert(std::is_trivially_copyable<T>::value, "Checkpoint::value needs a trivially copyable type");
    if (!loading_) return put(name, std::vector<std::uint64_t>{1}, &v, sizeof(T));
    const Record& r = get(name, sizeof(T));
    std::memcpy(&v, r.bytes.data(), sizeof(T));
  }
  void value(const std::string& name, std::string& s);

  template <class T>
  void vector(const std::string& name, std::vector<T>& v) {
    static_assert(std::is_trivially_copyable<T>::value, "Checkpoint::vector needs trivially copyable elements");
    if (!loading_) return put(name, std::vector<std::uint64_t>{std::uint64_t(v.size())}, v.data(), v.size() * sizeof(T));
    const Record& r = get(name, std::size_t(-1));
    if (r.bytes.size() % sizeof(T) != 0) fail(name, "holds " + std::to_string(r.bytes.size()) + " bytes, not whole elements");
    v.resize(r.bytes.size() / sizeof(T));
    if (!v.empty()) std::memcpy(v.data(), r.bytes.data(), r.bytes.size());
  }

  // A Kokkos View (any memory space, contiguous). Loading into an unallocated View allocates it
  // with the saved extents; into an allocated one, the extents must match.
  template <class View>
  void view(const std::string& name, View& v) {
    using T = typename View::non_const_value_type;
    static_assert(std::is_trivially_copyable<T>::value, "Checkpoint::view needs trivially copyable values");
    if (!loading_) {
      std::vector<std::uint64_t> ext;
      for (unsigned r = 0; r < View::rank; ++r) ext.push_back(v.extent(r));
      auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
      if (v.span() != v.size()) fail(name, "is not contiguous");
      return put(name, ext, h.data(), v.size() * sizeof(T));
    }
    const Record& r = get(name, std::size_t(-1));
    if (r.extents.size() != View::rank) fail(name, "has rank " + std::to_string(r.extents.size()) + ", expected " + std::to_string(View::rank));
    if (v.size() == 0 && r.bytes.size() > 0) {
      static_assert(View::rank_dynamic <= 2, "Checkpoint::view allocates Views with at most 2 runtime extents");
      if constexpr (View::rank_dynamic == 1) v = View(v.label().empty() ? name : v.label(), r.extents[0]);
      if constexpr (View::rank_dynamic == 2) v = View(v.label().empty() ? name : v.label(), r.extents[0], r.extents[1]);
    }
    for (unsigned k = 0; k < View::rank; ++k)
      if (r.extents[k] != v.extent(k))
        fail(name, "has extent " + std::to_string(r.extents[k]) + " along axis " + std::to_string(k) + ", the run has " +
                       std::to_string(v.extent(k)));
    if (v.size() == 0) return;
    auto h = Kokkos::create_mirror_view(Kokkos::HostSpace(), v);
    std::memcpy(h.data(), r.bytes.data(), r.bytes.size());
    Kokkos::deep_copy(v, h);
  }

  bool has(const std::string& name) const { return records_.count(prefix_ + name) > 0; }

 private:
  struct Record {
    std::vector<std::uint64_t> extents;
    std::vector<unsigned char> bytes;
  };
  bool loading_ = false;
  std::string prefix_;
  std::map<std::string, Record> records_;
  void put(const std::string& name, const std::vector<std::uint64_t>& extents, const void* data, std::size_t bytes);
  // The record; its size must be `bytes` unless bytes == size_t(-1).
  const Record& get(const std::string& name, std::size_t bytes) const;
  [[noreturn]] void fail(const std::string& name, const std::string& what) const;
};

}  // namespace splatsim
