#include "world/checkpoint.hpp"

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "common/errors.hpp"

namespace splatsim {

namespace {
constexpr char kMagic[16] = "SPLATSIM-CKPT-1";  // 15 characters and the terminating zero

template <class T>
void put_raw(std::ostream& o, const T& v) {
  o.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
bool get_raw(std::istream& in, T& v) {
  return bool(in.read(reinterpret_cast<char*>(&v), sizeof(T)));
}
}  // namespace

Checkpoint Checkpoint::for_saving() { return Checkpoint(); }

void Checkpoint::put(const std::string& name, const std::vector<std::uint64_t>& extents, const void* data,
                     std::size_t bytes) {
  Record& r = records_[prefix_ + name];
  r.extents = extents;
  r.bytes.assign(static_cast<const unsigned char*>(data), static_cast<const unsigned char*>(data) + bytes);
}

const Checkpoint::Record& Checkpoint::get(const std::string& name, std::size_t bytes) const {
  const auto it = records_.find(prefix_ + name);
  if (it == records_.end()) fail(name, "is missing");
  if (bytes != std::size_t(-1) && it->second.bytes.size() != bytes)
    fail(name, "holds " + std::to_string(it->second.bytes.size()) + " bytes, expected " + std::to_string(bytes));
  return it->second;
}

void Checkpoint::fail(const std::string& name, const std::string& what) const {
  throw CheckpointError("checkpoint record '" + prefix_ + name + "' " + what);
}

void Checkpoint::value(const std::string& name, std::string& s) {
  std::vector<char> v(s.begin(), s.end());
  vector(name, v);
  if (loading_) s.assign(v.begin(), v.end());
}

void Checkpoint::save(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    if (!o) throw ResourceError("cannot write checkpoint " + tmp + ": " + std::error_code(errno, std::generic_category()).message());
    o.write(kMagic, sizeof kMagic);
    put_raw(o, std::uint64_t(records_.size()));
    for (const auto& [name, r] : records_) {
      put_raw(o, std::uint64_t(name.size()));
      o.write(name.data(), std::streamsize(name.size()));
      put_raw(o, std::uint64_t(r.extents.size()));
      for (std::uint64_t e : r.extents) put_raw(o, e);
      put_raw(o, std::uint64_t(r.bytes.size()));
      o.write(reinterpret_cast<const char*>(r.bytes.data()), std::streamsize(r.bytes.size()));
    }
    o.flush();
    if (!o) {
      const std::error_code why(errno, std::generic_category());
      std::remove(tmp.c_str());
      throw ResourceError("cannot write checkpoint " + tmp + ": " + why.message());
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw ResourceError("cannot write checkpoint " + path + ": renaming " + tmp + " failed: " + ec.message());
  }
}

Checkpoint Checkpoint::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("no checkpoint " + path + " (was the run started with checkpoints on?)");
  char magic[sizeof kMagic];
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    throw CheckpointError(path + " is not a splatsim checkpoint");
  Checkpoint c;
  c.loading_ = true;
  std::uint64_t n = 0;
  auto bad = [&] { return CheckpointError(path + ": truncated or corrupt checkpoint"); };
  if (!get_raw(in, n) || n > (1u << 24)) throw bad();
  for (std::uint64_t i = 0; i < n; ++i) {
    std::uint64_t len = 0, rank = 0, bytes = 0;
    if (!get_raw(in, len) || len > 4096) throw bad();
    std::string name(len, '\0');
    if (!in.read(&name[0], std::streamsize(len)) || !get_raw(in, rank) || rank > 8) throw bad();
    Record r;
    r.extents.resize(rank);
    for (auto& e : r.extents)
      if (!get_raw(in, e)) throw bad();
    if (!get_raw(in, bytes) || bytes > (1ull << 40)) throw bad();
    r.bytes.resize(bytes);
    if (bytes && !in.read(reinterpret_cast<char*>(r.bytes.data()), std::streamsize(bytes))) throw bad();
    c.records_.emplace(std::move(name), std::move(r));
  }
  return c;
}

}  // namespace splatsim
