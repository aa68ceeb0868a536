#include "io/ply_gaussians.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_set>
#include <vector>

#include "common/errors.hpp"

namespace splatsim {
namespace {

#if defined(__BYTE_ORDER__) && defined(__ORDER_BIG_ENDIAN__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
constexpr bool kHostLittle = false;
#else
constexpr bool kHostLittle = true;
#endif

constexpr std::size_t kMaxHeaderBytes = 1u << 20;      // 1 MiB: trained headers are ~1.5 KB
constexpr std::size_t kReadChunkBytes = 16u << 20;     // binary payload is read in blocks of this
constexpr std::size_t kConvertBytes = 128u << 10;     // converted column by column in blocks of this
constexpr std::size_t kWriteChunkVertices = 1u << 16;  // vertices per fwrite
constexpr std::size_t kMaxAsciiToken = 256;

[[noreturn]] void fail(const std::string& path, const std::string& why) { throw InputError(path + ": " + why); }
// Writing: the file system refused (disk full, no folder, no permission): a resource failure.
[[noreturn]] void fail_write(const std::string& path, const std::string& why) { throw ResourceError(path + ": " + why); }

// a * b in decimal, without overflow (exact below 2^64, else a lower bound message).
std::string product_string(std::uint64_t a, std::uint64_t b) {
  if (b != 0 && a > std::numeric_limits<std::uint64_t>::max() / b) return "more than 18446744073709551615";
  return std::to_string(a * b);
}

// ---- property types -----------------------------------------------------------------------

enum class PType { I8, U8, I16, U16, I32, U32, F32, F64 };

bool parse_type(std::string_view s, PType& t) {
  if (s == "char" || s == "int8") t = PType::I8;
  else if (s == "uchar" || s == "uint8") t = PType::U8;
  else if (s == "short" || s == "int16") t = PType::I16;
  else if (s == "ushort" || s == "uint16") t = PType::U16;
  else if (s == "int" || s == "int32") t = PType::I32;
  else if (s == "uint" || s == "uint32") t = PType::U32;
  else if (s == "float" || s == "float32") t = PType::F32;
  else if (s == "double" || s == "float64") t = PType::F64;
  else return false;
  return true;
}

std::size_t type_size(PType t) {
  switch (t) {
    case PType::I8: case PType::U8: return 1;
    case PType::I16: case PType::U16: return 2;
    case PType::I32: case PType::U32: case PType::F32: return 4;
    case PType::F64: return 8;
  }
  return 0;
}

// ---- header -------------------------------------------------------------------------------

enum class Format { BinaryLE, BinaryBE, Ascii };

struct Property {
  std::string name;
  PType type = PType::F32;
  bool is_list = false;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
  bool has_list() const {
    return std::any_of(props.begin(), props.end(), [](const Property& p) { return p.is_list; });
  }
  std::uint64_t stride() const {
    std::uint64_t s = 0;
    for (const Property& p : props) s += type_size(p.type);
    return s;
  }
};

struct Header {
  Format format = Format::BinaryLE;
  std::vector<Element> elements;
  std::size_t vertex_index = 0;
  std::uint64_t data_start = 0;  // byte offset just after "end_header\n"
};

std::vector<std::string_view> split_ws(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t b = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

bool parse_u64(std::string_view s, std::uint64_t& v) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

Header parse_header(const std::string& path, std::FILE* f, std::uint64_t file_size) {
  const std::size_t want = std::size_t(std::min<std::uint64_t>(file_size, kMaxHeaderBytes));
  std::string buf(want, '\0');
  const std::size_t got = want ? std::fread(buf.data(), 1, want, f) : 0;
  buf.resize(got);
  if (got < 3 || buf.compare(0, 3, "ply") != 0 ||
      !(got == 3 || buf[3] == '\n' || (buf[3] == '\r' && got > 4 && buf[4] == '\n')))
    fail(path, "not a PLY file (it does not start with the line 'ply')");

  Header h;
  bool have_format = false, have_vertex = false;
  std::size_t pos = 0, line_no = 0;
  for (;;) {
    const std::size_t nl = buf.find('\n', pos);
    if (nl == std::string::npos) {
      if (file_size > kMaxHeaderBytes)
        fail(path, "no end_header in the first " + std::to_string(kMaxHeaderBytes) + " bytes (header too large or not a PLY file)");
      fail(path, "truncated header: the file ends (" + std::to_string(file_size) + " bytes) before end_header");
    }
    std::string_view line(buf.data() + pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 1) continue;  // "ply"
    const auto tok = split_ws(line);
    const std::string where = "header line " + std::to_string(line_no) + " ('" + std::string(line.substr(0, 80)) + "'): ";
    if (tok.empty()) continue;
    const std::string_view kw = tok[0];
    if (kw == "comment" || kw == "obj_info") continue;
    if (kw == "end_header") {
      if (tok.size() != 1) fail(path, where + "unexpected text after end_header");
      break;
    }
    if (kw == "format") {
      if (have_format) fail(path, where + "second format line");
      if (tok.size() != 3) fail(path, where + "expected 'format <binary_little_endian|binary_big_endian|ascii> 1.0'");
      if (tok[1] == "binary_little_endian") h.format = Format::BinaryLE;
      else if (tok[1] == "binary_big_endian") h.format = Format::BinaryBE;
      else if (tok[1] == "ascii") h.format = Format::Ascii;
      else fail(path, where + "unsupported format '" + std::string(tok[1]) + "'");
      if (tok[2] != "1.0" && tok[2] != "1") fail(path, where + "unsupported PLY version '" + std::string(tok[2]) + "' (only 1.0)");
      have_format = true;
      continue;
    }
    if (kw == "element") {
      if (tok.size() != 3) fail(path, where + "expected 'element <name> <count>'");
      Element e;
      e.name = std::string(tok[1]);
      if (!parse_u64(tok[2], e.count)) fail(path, where + "element count '" + std::string(tok[2]) + "' is not a non-negative integer");
      if (e.name == "vertex") {
        if (have_vertex) fail(path, where + "second 'element vertex'");
        have_vertex = true;
        h.vertex_index = h.elements.size();
      }
      h.elements.push_back(std::move(e));
      continue;
    }
    if (kw == "property") {
      if (h.elements.empty()) fail(path, where + "property before any element");
      Element& e = h.elements.back();
      Property p;
      if (tok.size() >= 2 && tok[1] == "list") {
        PType ct, it;
        if (tok.size() != 5 || !parse_type(tok[2], ct) || !parse_type(tok[3], it))
          fail(path, where + "expected 'property list <count type> <item type> <name>'");
        p.is_list = true;
        p.type = it;
        p.name = std::string(tok[4]);
      } else {
        if (tok.size() != 3) fail(path, where + "expected 'property <type> <name>'");
        if (!parse_type(tok[1], p.type)) fail(path, where + "unknown property type '" + std::string(tok[1]) + "'");
        p.name = std::string(tok[2]);
      }
      for (const Property& q : e.props)
        if (q.name == p.name) fail(path, where + "duplicate property '" + p.name + "' in element '" + e.name + "'");
      e.props.push_back(std::move(p));
      continue;
    }
    fail(path, where + "unknown header keyword '" + std::string(kw) + "'");
  }
  if (!have_format) fail(path, "header has no format line");
  if (!have_vertex) fail(path, "header has no 'element vertex'");
  h.data_start = pos;
  return h;
}

// ---- property roles -----------------------------------------------------------------------

enum class Role { Xyz, Normal, Dc, Rest, Opacity, Scale, Rot, Extra };

// name == prefix + decimal index (no sign, no leading zeros).
bool suffix_index(std::string_view name, std::string_view prefix, int& idx) {
  if (name.size() <= prefix.size() || name.substr(0, prefix.size()) != prefix) return false;
  const std::string_view d = name.substr(prefix.size());
  if (d.size() > 6 || (d.size() > 1 && d[0] == '0')) return false;
  int v = 0;
  for (char c : d) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  idx = v;
  return true;
}

Role classify(std::string_view n, int& idx) {
  idx = 0;
  if (n == "x" || n == "y" || n == "z") { idx = n[0] - 'x'; return Role::Xyz; }
  if (n == "nx" || n == "ny" || n == "nz") { idx = n[1] - 'x'; return Role::Normal; }
  if (n == "opacity") return Role::Opacity;
  if (suffix_index(n, "f_rest_", idx)) return Role::Rest;
  if (suffix_index(n, "f_dc_", idx) && idx < 3) return Role::Dc;
  if (suffix_index(n, "scale_", idx) && idx < 3) return Role::Scale;
  if (suffix_index(n, "rot_", idx) && idx < 4) return Role::Rot;
  idx = 0;
  return Role::Extra;
}

// Where each vertex property goes in the cloud.
struct Target {
  PType type;
  std::size_t offset;  // byte offset within a binary vertex record
  float* dst;
  std::size_t dst_stride;
};

// Lays out the cloud from the vertex element's properties and returns one target per property.
std::vector<Target> plan_targets(const std::string& path, const Element& v, GaussianCloud& c) {
  for (const Property& p : v.props)
    if (p.is_list) fail(path, "vertex property '" + p.name + "' is a list; list properties are not supported in Gaussian files");

  struct Slot { Role role; int idx; };
  std::vector<Slot> slots;
  bool xyz[3] = {}, nrm[3] = {}, dc[3] = {}, sc[3] = {}, rt[4] = {};
  bool have_opacity = false;
  std::vector<int> rest_idx;
  std::vector<std::string> extra_names;
  for (const Property& p : v.props) {
    Slot s;
    s.role = classify(p.name, s.idx);
    switch (s.role) {
      case Role::Xyz: xyz[s.idx] = true; break;
      case Role::Normal: nrm[s.idx] = true; break;
      case Role::Dc: dc[s.idx] = true; break;
      case Role::Scale: sc[s.idx] = true; break;
      case Role::Rot: rt[s.idx] = true; break;
      case Role::Opacity: have_opacity = true; break;
      case Role::Rest: rest_idx.push_back(s.idx); break;
      case Role::Extra: s.idx = int(extra_names.size()); extra_names.push_back(p.name); break;
    }
    slots.push_back(s);
  }
  std::string missing;
  const char* xyz_n[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    if (!xyz[k]) missing += std::string(missing.empty() ? "" : ", ") + xyz_n[k];
  for (int k = 0; k < 3; ++k)
    if (!sc[k]) missing += std::string(missing.empty() ? "" : ", ") + "scale_" + std::to_string(k);
  for (int k = 0; k < 4; ++k)
    if (!rt[k]) missing += std::string(missing.empty() ? "" : ", ") + "rot_" + std::to_string(k);
  if (!missing.empty()) fail(path, "vertex element lacks required propert" + std::string(missing.find(',') == std::string::npos ? "y " : "ies ") + missing);
  const int n_nrm = int(nrm[0]) + int(nrm[1]) + int(nrm[2]);
  if (n_nrm != 0 && n_nrm != 3) fail(path, "vertex element has only some of nx, ny, nz");
  const int n_dc = int(dc[0]) + int(dc[1]) + int(dc[2]);
  if (n_dc != 0 && n_dc != 3) fail(path, "vertex element has only some of f_dc_0, f_dc_1, f_dc_2");

  const int K = int(rest_idx.size());
  int degree = -1;
  for (int d = 0; d <= 3; ++d)
    if (K == 3 * ((d + 1) * (d + 1) - 1)) degree = d;
  if (degree < 0)
    fail(path, std::to_string(K) + " f_rest_* properties; expected 0, 9, 24 or 45 (SH degree 0, 1, 2 or 3)");
  std::sort(rest_idx.begin(), rest_idx.end());
  for (int k = 0; k < K; ++k)
    if (rest_idx[k] != k) fail(path, "f_rest_* properties are not f_rest_0 .. f_rest_" + std::to_string(K - 1) + " (missing f_rest_" + std::to_string(k) + ")");

  c.sh_degree = degree;
  c.has_normals = n_nrm == 3;
  c.extras.clear();
  for (const std::string& n : extra_names) c.extras.push_back(GaussianCloud::Extra{n, {}});
  c.resize(std::size_t(v.count));
  if (!have_opacity) std::fill(c.opacity.begin(), c.opacity.end(), 0.0f);
  if (v.count == 0) return {};  // no rows: no pointers into the (empty) arrays

  std::vector<Target> t;
  std::size_t off = 0;
  for (std::size_t i = 0; i < v.props.size(); ++i) {
    const Slot& s = slots[i];
    Target g{v.props[i].type, off, nullptr, 1};
    switch (s.role) {
      case Role::Xyz: g.dst = c.xyz.data() + s.idx; g.dst_stride = 3; break;
      case Role::Normal: g.dst = c.normal.data() + s.idx; g.dst_stride = 3; break;
      case Role::Dc: g.dst = c.f_dc.data() + s.idx; g.dst_stride = 3; break;
      case Role::Rest: g.dst = c.f_rest.data() + s.idx; g.dst_stride = std::size_t(K); break;
      case Role::Opacity: g.dst = c.opacity.data(); g.dst_stride = 1; break;
      case Role::Scale: g.dst = c.scale.data() + s.idx; g.dst_stride = 3; break;
      case Role::Rot: g.dst = c.rot.data() + s.idx; g.dst_stride = 4; break;
      case Role::Extra: g.dst = c.extras[std::size_t(s.idx)].values.data(); g.dst_stride = 1; break;
    }
    off += type_size(g.type);
    t.push_back(g);
  }
  return t;
}

// ---- binary conversion --------------------------------------------------------------------

template <class U>
inline U bswap(U v) {
  if constexpr (sizeof(U) == 1) return v;
  else if constexpr (sizeof(U) == 2) return U(__builtin_bswap16(std::uint16_t(v)));
  else if constexpr (sizeof(U) == 4) return U(__builtin_bswap32(std::uint32_t(v)));
  else return U(__builtin_bswap64(std::uint64_t(v)));
}

template <std::size_t N> struct UInt;
template <> struct UInt<1> { using type = std::uint8_t; };
template <> struct UInt<2> { using type = std::uint16_t; };
template <> struct UInt<4> { using type = std::uint32_t; };
template <> struct UInt<8> { using type = std::uint64_t; };

template <class Src, bool Swap>
void convert_column(const unsigned char* rec, std::size_t stride, std::size_t n, float* dst, std::size_t dstride) {
  using U = typename UInt<sizeof(Src)>::type;
  for (std::size_t i = 0; i < n; ++i) {
    U u;
    std::memcpy(&u, rec + i * stride, sizeof(U));
    if constexpr (Swap) u = bswap(u);
    Src v;
    std::memcpy(&v, &u, sizeof(Src));
    dst[i * dstride] = static_cast<float>(v);
  }
}

template <bool Swap>
void convert_target(const Target& t, const unsigned char* block, std::size_t stride, std::size_t n, float* dst) {
  const unsigned char* rec = block + t.offset;
  switch (t.type) {
    case PType::I8: convert_column<std::int8_t, Swap>(rec, stride, n, dst, t.dst_stride); break;
    case PType::U8: convert_column<std::uint8_t, Swap>(rec, stride, n, dst, t.dst_stride); break;
    case PType::I16: convert_column<std::int16_t, Swap>(rec, stride, n, dst, t.dst_stride); break;
    case PType::U16: convert_column<std::uint16_t, Swap>(rec, stride, n, dst, t.dst_stride); break;
    case PType::I32: convert_column<std::int32_t, Swap>(rec, stride, n, dst, t.dst_stride); break;
    case PType::U32: convert_column<std::uint32_t, Swap>(rec, stride, n, dst, t.dst_stride); break;
    case PType::F32: convert_column<float, Swap>(rec, stride, n, dst, t.dst_stride); break;
    case PType::F64: convert_column<double, Swap>(rec, stride, n, dst, t.dst_stride); break;
  }
}

struct FileCloser {
  void operator()(std::FILE* f) const { if (f) std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

bool seek_to(std::FILE* f, std::uint64_t off) {
  if (off > std::uint64_t(std::numeric_limits<long>::max())) return false;
  return std::fseek(f, long(off), SEEK_SET) == 0;
}

void read_binary(const std::string& path, std::FILE* f, std::uint64_t file_size, const Header& h, GaussianCloud& c) {
  // Skip the elements before the vertex element (fixed-size records only).
  std::uint64_t off = h.data_start;
  for (std::size_t e = 0; e < h.vertex_index; ++e) {
    const Element& el = h.elements[e];
    if (el.has_list())
      fail(path, "element '" + el.name + "' before the vertex element has list properties; list properties are not supported");
    const std::uint64_t avail = file_size - off;
    const std::uint64_t stride = el.stride();
    if (stride > 0 && el.count > avail / stride)
      fail(path, "truncated: element '" + el.name + "' needs " + product_string(el.count, stride) +
                     " bytes, file has " + std::to_string(avail) + " after offset " + std::to_string(off));
    off += el.count * stride;
  }
  const Element& v = h.elements[h.vertex_index];
  for (const Property& p : v.props)
    if (p.is_list) fail(path, "vertex property '" + p.name + "' is a list; list properties are not supported in Gaussian files");
  const std::uint64_t stride = v.stride();
  const std::uint64_t avail = file_size - off;
  if (stride > 0 && v.count > avail / stride)
    fail(path, "truncated payload: expected " + product_string(v.count, stride) + " bytes of vertex data (" + std::to_string(v.count) +
                   " vertices x " + std::to_string(stride) + " bytes), file has " + std::to_string(avail));

  const std::vector<Target> targets = plan_targets(path, v, c);  // allocates count-sized arrays
  if (v.count == 0) return;
  if (!seek_to(f, off)) fail(path, "cannot seek to the vertex data at byte " + std::to_string(off));

  const bool swap = (h.format == Format::BinaryBE) == kHostLittle;
  const std::size_t chunk = std::size_t(std::max<std::uint64_t>(1, kReadChunkBytes / stride));
  const std::size_t sub = std::size_t(std::max<std::uint64_t>(1, kConvertBytes / stride));
  std::vector<unsigned char> block(std::size_t(std::min<std::uint64_t>(chunk, v.count) * stride));
  for (std::size_t first = 0; first < v.count; first += chunk) {
    const std::size_t n = std::size_t(std::min<std::uint64_t>(chunk, v.count - first));
    const std::size_t bytes = n * std::size_t(stride);
    if (std::fread(block.data(), 1, bytes, f) != bytes)
      fail(path, "read error in the vertex data near vertex " + std::to_string(first) + (std::ferror(f) ? std::string(": ") + std::strerror(errno) : " (file shrank?)"));
    // Column by column over cache-sized sub-blocks (the record block stays in L2).
    for (std::size_t sb = 0; sb < n; sb += sub) {
      const std::size_t m = std::min(sub, n - sb);
      const unsigned char* rec = block.data() + sb * std::size_t(stride);
      for (const Target& t : targets) {
        float* dst = t.dst + (first + sb) * t.dst_stride;
        if (swap) convert_target<true>(t, rec, std::size_t(stride), m, dst);
        else convert_target<false>(t, rec, std::size_t(stride), m, dst);
      }
    }
  }
}

// ---- ascii --------------------------------------------------------------------------------

// Whitespace-separated tokens from a FILE*, read in blocks (bounded memory).
class Tokenizer {
 public:
  explicit Tokenizer(std::FILE* f) : f_(f), buf_(1u << 20) {}
  // False at end of file. too_long is set (and tok left unset) for an overlong token.
  bool next(std::string_view& tok, bool& too_long) {
    too_long = false;
    for (;;) {  // skip whitespace, refilling as needed
      while (pos_ < end_ && is_space(buf_[pos_])) ++pos_;
      if (pos_ < end_) break;
      if (!read_more(0)) return false;
    }
    std::size_t b = pos_;
    for (;;) {
      while (pos_ < end_ && !is_space(buf_[pos_])) ++pos_;
      if (pos_ < end_ || eof_) break;  // ended by whitespace or by the end of the file
      const std::size_t keep = pos_ - b;  // the token runs into the end of the buffer
      if (keep > kMaxAsciiToken) { too_long = true; return true; }
      std::memmove(buf_.data(), buf_.data() + b, keep);
      b = 0;
      read_more(keep);
    }
    if (pos_ - b > kMaxAsciiToken) { too_long = true; return true; }
    tok = std::string_view(buf_.data() + b, pos_ - b);
    return true;
  }

 private:
  static bool is_space(char ch) { return ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r' || ch == '\f' || ch == '\v'; }
  // Keeps the first `keep` bytes of the buffer and appends fresh data after them.
  bool read_more(std::size_t keep) {
    pos_ = keep;
    end_ = keep;
    if (eof_) return false;
    const std::size_t room = buf_.size() - keep;
    const std::size_t got = std::fread(buf_.data() + keep, 1, room, f_);
    if (got < room) eof_ = true;
    end_ = keep + got;
    return got > 0;
  }
  std::FILE* f_;
  std::vector<char> buf_;
  std::size_t pos_ = 0, end_ = 0;
  bool eof_ = false;
};

bool parse_ascii_value(std::string_view tok, PType t, float& out) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  const char* b = tok.data();
  const char* e = tok.data() + tok.size();
  if (t == PType::F32) {
    float v;
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || r.ptr != e) {
      // from_chars reports out-of-range for overflow/underflow; accept what strtof makes of it.
      if (r.ec == std::errc::result_out_of_range && r.ptr == e) {
        out = std::strtof(std::string(tok).c_str(), nullptr);
        return true;
      }
      return false;
    }
    out = v;
    return true;
  }
  if (t == PType::F64) {
    double v;
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || r.ptr != e) {
      if (r.ec == std::errc::result_out_of_range && r.ptr == e) {
        out = static_cast<float>(std::strtod(std::string(tok).c_str(), nullptr));
        return true;
      }
      return false;
    }
    out = static_cast<float>(v);
    return true;
  }
  std::int64_t v;
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e) return false;
  std::int64_t lo = 0, hi = 0;
  switch (t) {
    case PType::I8: lo = -128; hi = 127; break;
    case PType::U8: lo = 0; hi = 255; break;
    case PType::I16: lo = -32768; hi = 32767; break;
    case PType::U16: lo = 0; hi = 65535; break;
    case PType::I32: lo = std::numeric_limits<std::int32_t>::min(); hi = std::numeric_limits<std::int32_t>::max(); break;
    default: lo = 0; hi = std::numeric_limits<std::uint32_t>::max(); break;
  }
  if (v < lo || v > hi) return false;
  out = static_cast<float>(v);
  return true;
}

const char* type_name(PType t) {
  switch (t) {
    case PType::I8: return "char";
    case PType::U8: return "uchar";
    case PType::I16: return "short";
    case PType::U16: return "ushort";
    case PType::I32: return "int";
    case PType::U32: return "uint";
    case PType::F32: return "float";
    case PType::F64: return "double";
  }
  return "?";
}

void read_ascii(const std::string& path, std::FILE* f, std::uint64_t file_size, const Header& h, GaussianCloud& c) {
  const Element& v = h.elements[h.vertex_index];
  for (const Property& p : v.props)
    if (p.is_list) fail(path, "vertex property '" + p.name + "' is a list; list properties are not supported in Gaussian files");
  // Every value takes at least one character and one separator: bound the count by the size.
  const std::uint64_t avail = file_size - h.data_start;
  const std::uint64_t per_vertex = 2 * std::uint64_t(v.props.size());
  if (per_vertex > 0 && v.count > (avail + 1) / per_vertex)
    fail(path, "truncated payload: " + std::to_string(v.count) + " vertices of " + std::to_string(v.props.size()) +
                   " ascii values need at least 2 bytes per value (" + product_string(v.count, per_vertex) +
                   " bytes), file has " + std::to_string(avail));
  for (std::size_t e = 0; e < h.vertex_index; ++e)
    if (h.elements[e].has_list())
      fail(path, "element '" + h.elements[e].name + "' before the vertex element has list properties; list properties are not supported");

  if (!seek_to(f, h.data_start)) fail(path, "cannot seek to the data");
  Tokenizer tz(f);
  std::string_view tok;
  bool too_long = false;
  auto next = [&](const std::string& what) {
    if (!tz.next(tok, too_long)) fail(path, "truncated ascii data: file ends before " + what);
    if (too_long) fail(path, "ascii value longer than " + std::to_string(kMaxAsciiToken) + " characters at " + what);
  };
  for (std::size_t e = 0; e < h.vertex_index; ++e) {
    const Element& el = h.elements[e];
    if (el.props.empty()) continue;  // no values to skip, whatever the count
    for (std::uint64_t i = 0; i < el.count; ++i)
      for (const Property& p : el.props) {
        next("element '" + el.name + "' item " + std::to_string(i));
        float dummy;
        if (!parse_ascii_value(tok, p.type, dummy))
          fail(path, "bad ascii value '" + std::string(tok) + "' for " + type_name(p.type) + " property '" + p.name + "' of element '" + el.name + "' item " + std::to_string(i));
      }
  }
  const std::vector<Target> targets = plan_targets(path, v, c);
  for (std::uint64_t i = 0; i < v.count; ++i)
    for (std::size_t k = 0; k < targets.size(); ++k) {
      if (!tz.next(tok, too_long))
        fail(path, "truncated ascii data: expected " + std::to_string(v.count) + " vertices, file ends in vertex " + std::to_string(i));
      if (too_long) fail(path, "ascii value longer than " + std::to_string(kMaxAsciiToken) + " characters in vertex " + std::to_string(i));
      const Target& t = targets[k];
      if (!parse_ascii_value(tok, t.type, t.dst[i * t.dst_stride]))
        fail(path, "bad ascii value '" + std::string(tok) + "' for " + type_name(t.type) + " property '" + v.props[k].name + "' of vertex " + std::to_string(i));
    }
}

// ---- writing ------------------------------------------------------------------------------

void check_cloud(const std::string& path, const GaussianCloud& c) {
  auto bad = [&](const std::string& why) { throw std::invalid_argument("write_gaussian_ply(" + path + "): " + why); };
  if (c.sh_degree < 0 || c.sh_degree > 3) bad("sh_degree " + std::to_string(c.sh_degree) + " is not 0..3");
  const std::size_t n = c.count;
  auto need = [&](const std::vector<float>& a, std::size_t per, const char* name) {
    if (a.size() != n * per)
      bad(std::string(name) + " has " + std::to_string(a.size()) + " values, expected " + std::to_string(n * per) + " for " + std::to_string(n) + " Gaussians");
  };
  need(c.xyz, 3, "xyz");
  if (c.has_normals) need(c.normal, 3, "normal");
  need(c.f_dc, 3, "f_dc");
  need(c.f_rest, std::size_t(c.rest_per_gaussian()), "f_rest");
  need(c.opacity, 1, "opacity");
  need(c.scale, 3, "scale");
  need(c.rot, 4, "rot");
  std::unordered_set<std::string> names;
  for (const GaussianCloud::Extra& e : c.extras) {
    if (e.name.empty()) bad("an extra property has an empty name");
    for (char ch : e.name)
      if (static_cast<unsigned char>(ch) <= ' ' || static_cast<unsigned char>(ch) >= 127)
        bad("extra property name '" + e.name + "' has whitespace or non-printable characters");
    int idx;
    if (classify(e.name, idx) != Role::Extra) bad("extra property name '" + e.name + "' clashes with a standard 3DGS property");
    if (!names.insert(e.name).second) bad("duplicate extra property '" + e.name + "'");
    if (e.values.size() != n) bad("extra '" + e.name + "' has " + std::to_string(e.values.size()) + " values, expected " + std::to_string(n));
  }
}

}  // namespace

GaussianCloud read_gaussian_ply(const std::string& path, std::vector<std::string>* warnings) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) fail(path, "cannot open: no such file");
  if (!std::filesystem::is_regular_file(st)) fail(path, "cannot open: not a regular file");
  const std::uint64_t file_size = std::filesystem::file_size(path, ec);
  if (ec) fail(path, "cannot read the file size: " + ec.message());
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) fail(path, std::string("cannot open: ") + std::strerror(errno));

  const Header h = parse_header(path, f.get(), file_size);
  GaussianCloud c;
  if (h.format == Format::Ascii) read_ascii(path, f.get(), file_size, h, c);
  else read_binary(path, f.get(), file_size, h, c);
  if (warnings) {
    const Element& v = h.elements[h.vertex_index];
    const bool opacity = std::any_of(v.props.begin(), v.props.end(), [](const Property& p) { return p.name == "opacity"; });
    if (!opacity && c.count > 0)
      warnings->push_back(path + ": no opacity property: all " + std::to_string(c.count) +
                          " Gaussians get opacity 0.5 (logit 0)");
    // Bytes after the last declared element of a binary file (every element fixed-size there).
    if (h.format != Format::Ascii) {
      std::uint64_t end = h.data_start;
      bool fixed = true;
      for (const Element& e : h.elements) {
        fixed = fixed && !e.has_list();
        end += e.count * e.stride();
      }
      if (fixed && file_size > end)
        warnings->push_back(path + ": " + std::to_string(file_size - end) + " bytes after the " + std::to_string(c.count) +
                            " declared vertices (and the elements after them) are ignored");
    }
  }
  return c;
}

void write_gaussian_ply(const std::string& path, const GaussianCloud& c) {
  check_cloud(path, c);
  const int K = c.rest_per_gaussian();
  const std::size_t n = c.count;

  std::ostringstream hdr;
  hdr << "ply\nformat binary_little_endian 1.0\nelement vertex " << n << "\n";
  std::size_t nprops = 0;
  auto prop = [&](const std::string& name) { hdr << "property float " << name << "\n"; ++nprops; };
  prop("x"); prop("y"); prop("z");
  if (c.has_normals) { prop("nx"); prop("ny"); prop("nz"); }
  for (int k = 0; k < 3; ++k) prop("f_dc_" + std::to_string(k));
  for (int k = 0; k < K; ++k) prop("f_rest_" + std::to_string(k));
  prop("opacity");
  for (int k = 0; k < 3; ++k) prop("scale_" + std::to_string(k));
  for (int k = 0; k < 4; ++k) prop("rot_" + std::to_string(k));
  for (const GaussianCloud::Extra& e : c.extras) prop(e.name);
  hdr << "end_header\n";
  const std::string header = hdr.str();

  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) fail_write(path, "cannot create " + tmp + ": " + std::strerror(errno));
  auto abandon = [&](const std::string& reason) {
    const int err = errno;
    if (f) std::fclose(f);
    f = nullptr;
    std::remove(tmp.c_str());
    fail_write(path, reason + (err ? std::string(": ") + std::strerror(err) : std::string()));
  };
  errno = 0;
  if (std::fwrite(header.data(), 1, header.size(), f) != header.size()) abandon("write error in " + tmp);

  try {
    const std::size_t chunk = std::min(n, kWriteChunkVertices);
    std::vector<float> buf(chunk * nprops);
    for (std::size_t first = 0; first < n; first += chunk) {
      const std::size_t m = std::min(chunk, n - first);
      float* o = buf.data();
      for (std::size_t i = first; i < first + m; ++i) {
        for (int k = 0; k < 3; ++k) *o++ = c.xyz[3 * i + k];
        if (c.has_normals)
          for (int k = 0; k < 3; ++k) *o++ = c.normal[3 * i + k];
        for (int k = 0; k < 3; ++k) *o++ = c.f_dc[3 * i + k];
        const float* r = c.f_rest.data() + i * std::size_t(K);
        for (int k = 0; k < K; ++k) *o++ = r[k];
        *o++ = c.opacity[i];
        for (int k = 0; k < 3; ++k) *o++ = c.scale[3 * i + k];
        for (int k = 0; k < 4; ++k) *o++ = c.rot[4 * i + k];
        for (const GaussianCloud::Extra& e : c.extras) *o++ = e.values[i];
      }
      const std::size_t count = m * nprops;
      if constexpr (!kHostLittle) {
        for (std::size_t j = 0; j < count; ++j) {
          std::uint32_t u;
          std::memcpy(&u, &buf[j], 4);
          u = __builtin_bswap32(u);
          std::memcpy(&buf[j], &u, 4);
        }
      }
      if (std::fwrite(buf.data(), sizeof(float), count, f) != count) abandon("write error in " + tmp);
    }
  } catch (const std::bad_alloc&) {
    errno = 0;
    abandon("out of memory while writing " + tmp);
  }
  if (std::fflush(f) != 0) abandon("write error in " + tmp);
  const int rc = std::fclose(f);
  f = nullptr;
  if (rc != 0) abandon("write error when closing " + tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) abandon("cannot rename " + tmp + " to " + path);
}

}  // namespace splatsim
