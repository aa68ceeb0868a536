#include "io/ply_info.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

namespace splatsim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  bool empty() const { return !(lo <= hi); }
  double min() const { return empty() ? kNaN : lo; }
  double max() const { return empty() ? kNaN : hi; }
};

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

// %.4g, or "n/a" for NaN.
std::string num(double v) {
  if (std::isnan(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

nlohmann::json jnum(double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); }

}  // namespace

PlyInfo ply_info(const GaussianCloud& c) {
  PlyInfo info;
  info.count = c.count;
  info.sh_degree = c.sh_degree;
  info.has_normals = c.has_normals;
  Range box[3], op, sc;
  const bool have_op = c.opacity.size() >= c.count;
  const bool have_sc = c.scale.size() >= 3 * c.count;
  const bool have_xyz = c.xyz.size() >= 3 * c.count;
  for (std::size_t i = 0; i < c.count; ++i) {
    bool finite = true;
    if (have_xyz) {
      const float* p = &c.xyz[3 * i];
      if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) {
        for (int k = 0; k < 3; ++k) box[k].add(p[k]);
      } else {
        finite = false;
      }
    }
    if (have_op) {
      if (std::isfinite(c.opacity[i])) op.add(sigmoid(c.opacity[i]));
      else finite = false;
    }
    if (have_sc)
      for (int k = 0; k < 3; ++k) {
        const float s = c.scale[3 * i + k];
        if (std::isfinite(s)) sc.add(std::exp(double(s)));
        else finite = false;
      }
    if (!finite) ++info.nonfinite;
  }
  for (int k = 0; k < 3; ++k) {
    info.bbox_min[k] = box[k].min();
    info.bbox_max[k] = box[k].max();
  }
  info.opacity_min = op.min();
  info.opacity_max = op.max();
  info.scale_min = sc.min();
  info.scale_max = sc.max();
  for (const GaussianCloud::Extra& e : c.extras) info.extras.push_back(e.name);
  return info;
}

std::string format_ply_info(const PlyInfo& s) {
  std::ostringstream o;
  o << "gaussians:  " << s.count << "\n";
  o << "sh degree:  " << s.sh_degree << " (" << 3 * ((s.sh_degree + 1) * (s.sh_degree + 1) - 1) << " f_rest values)\n";
  o << "normals:    " << (s.has_normals ? "yes" : "no") << "\n";
  const char axis[3] = {'x', 'y', 'z'};
  o << "bbox:      ";
  for (int k = 0; k < 3; ++k) o << " " << axis[k] << " " << num(s.bbox_min[k]) << " .. " << num(s.bbox_max[k]) << (k < 2 ? "," : "");
  o << "\n";
  o << "opacity:    " << num(s.opacity_min) << " .. " << num(s.opacity_max) << " (after sigmoid)\n";
  o << "scale:      " << num(s.scale_min) << " .. " << num(s.scale_max) << " m (after exp)\n";
  if (s.nonfinite > 0) o << "non-finite: " << s.nonfinite << " Gaussians with NaN/Inf position, opacity or scale\n";
  o << "extras:     ";
  if (s.extras.empty()) o << "none";
  for (std::size_t i = 0; i < s.extras.size(); ++i) o << (i ? ", " : "") << s.extras[i];
  return o.str();  // no trailing newline, like ply_info_json
}

std::string ply_info_json(const PlyInfo& s) {
  nlohmann::json j;
  j["count"] = s.count;
  j["sh_degree"] = s.sh_degree;
  j["has_normals"] = s.has_normals;
  j["bbox"]["min"] = {jnum(s.bbox_min[0]), jnum(s.bbox_min[1]), jnum(s.bbox_min[2])};
  j["bbox"]["max"] = {jnum(s.bbox_max[0]), jnum(s.bbox_max[1]), jnum(s.bbox_max[2])};
  j["opacity"]["min"] = jnum(s.opacity_min);
  j["opacity"]["max"] = jnum(s.opacity_max);
  j["scale"]["min"] = jnum(s.scale_min);
  j["scale"]["max"] = jnum(s.scale_max);
  j["nonfinite"] = s.nonfinite;
  j["extras"] = s.extras;
  // Property names come from files: replace invalid UTF-8 rather than throw.
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace splatsim
