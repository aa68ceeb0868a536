#include "backends/embree/embree_scene.hpp"

#include <embree3/rtcore.h>

#include <Kokkos_Core.hpp>
#include <algorithm>
#include <cmath>
#include <string>

#include "common/errors.hpp"

namespace splatsim::embree {
namespace {

inline Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3d axpy(double s, const Vec3d& d, const Vec3d& a) { return {a[0] + s * d[0], a[1] + s * d[1], a[2] + s * d[2]}; }

std::string device_error(RTCDevice dev) {
  switch (rtcGetDeviceError(dev)) {
    case RTC_ERROR_NONE: return "none";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
    default: return "unknown error";
  }
}

struct PointQueryData {
  const TriMesh* mesh;
  Vec3d p;
  ClosestHit best;
};

bool point_query_cb(RTCPointQueryFunctionArguments* args) {
  auto* d = static_cast<PointQueryData*>(args->userPtr);
  const auto& f = d->mesh->faces[args->primID];
  const auto& V = d->mesh->vertices;
  const Vec3d c = closest_point_on_triangle(d->p, V[f[0]], V[f[1]], V[f[2]]);
  const Vec3d e = sub(d->p, c);
  const double dist = std::sqrt(dot(e, e));
  if (dist < d->best.distance) {
    d->best.distance = dist;
    d->best.point = c;
    d->best.face = args->primID;
    // Shrink the query sphere (float, rounded up so the true nearest stays inside).
    const float r = float(dist);
    args->query->radius = r >= dist ? r : std::nextafter(r, std::numeric_limits<float>::infinity());
    return true;
  }
  return false;
}

// Intersect context with room for every hit distance along one ray.
struct CountContext {
  RTCIntersectContext ctx;  // first member: Embree hands this pointer back to the filter
  static constexpr int kMax = 512;
  float t[kMax];
  signed char side[kMax];  // +1: leaving through the face's outward side, -1: entering
  int n = 0;
  int overflow = 0;
};

void count_filter(const RTCFilterFunctionNArguments* args) {
  auto* c = reinterpret_cast<CountContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const float t = RTCRayN_tfar(args->ray, args->N, i);  // the candidate hit's distance
    const float ndot = RTCRayN_dir_x(args->ray, args->N, i) * RTCHitN_Ng_x(args->hit, args->N, i) +
                       RTCRayN_dir_y(args->ray, args->N, i) * RTCHitN_Ng_y(args->hit, args->N, i) +
                       RTCRayN_dir_z(args->ray, args->N, i) * RTCHitN_Ng_z(args->hit, args->N, i);
    if (c->n < CountContext::kMax) {
      c->side[c->n] = ndot >= 0 ? 1 : -1;
      c->t[c->n++] = t;
    } else {
      ++c->overflow;
    }
    args->valid[i] = 0;  // reject: traversal goes on and reports every hit
  }
}

void fill_ray(RTCRay& r, const Ray& in) {
  r.org_x = float(in.origin[0]);
  r.org_y = float(in.origin[1]);
  r.org_z = float(in.origin[2]);
  r.dir_x = float(in.dir[0]);
  r.dir_y = float(in.dir[1]);
  r.dir_z = float(in.dir[2]);
  r.tnear = float(in.tnear);
  r.tfar = std::isinf(in.tfar) ? std::numeric_limits<float>::infinity() : float(in.tfar);
  r.time = 0;
  r.mask = 0xFFFFFFFFu;
  r.id = 0;
  r.flags = 0;
}

// 7 (and more) fixed directions, well spread (golden-angle spiral, rotated off the axes so
// that axis-aligned meshes are never hit edge-on).
Vec3d vote_direction(int i, int n) {
  const double ga = 2.399963229728653;  // golden angle
  const double z = 1.0 - (2.0 * i + 1.0) / n;
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  const double phi = ga * i + 0.3141;
  Vec3d d{r * std::cos(phi), r * std::sin(phi), z};
  // fixed irrational tilt about x
  const double a = 0.3727;
  return {d[0], std::cos(a) * d[1] - std::sin(a) * d[2], std::sin(a) * d[1] + std::cos(a) * d[2]};
}

}  // namespace

Vec3d closest_point_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3d bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return axpy(d1 / (d1 - d3), ab, a);
  const Vec3d cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return axpy(d2 / (d2 - d6), ac, a);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return axpy(w, sub(c, b), b);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return {a[0] + ab[0] * v + ac[0] * w, a[1] + ab[1] * v + ac[1] * w, a[2] + ab[2] * v + ac[2] * w};
}

struct EmbreeScene::Impl {
  TriMesh mesh;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  double size = 1;  // bounds diagonal
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

EmbreeScene::EmbreeScene(const TriMesh& mesh, int threads) : impl_(std::make_unique<Impl>()) {
  Impl& I = *impl_;
  I.mesh = mesh;
  if (mesh.faces.empty()) throw InputError("Embree scene: mesh has no faces");
  const Aabb b = mesh_bounds(mesh);
  I.size = std::sqrt(dot(sub(b.hi, b.lo), sub(b.hi, b.lo)));
  if (!(I.size > 0)) I.size = 1;
  if (threads <= 0) threads = Kokkos::DefaultHostExecutionSpace().concurrency();
  const std::string cfg = "threads=" + std::to_string(std::max(1, threads));
  I.device = rtcNewDevice(cfg.c_str());
  if (!I.device) throw std::runtime_error("Embree: cannot create a device (" + device_error(nullptr) + ")");
  I.scene = rtcNewScene(I.device);
  rtcSetSceneFlags(I.scene, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  rtcSetSceneBuildQuality(I.scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry g = rtcNewGeometry(I.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), mesh.vertices.size()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), mesh.faces.size()));
  if (!vb || !ib) {
    rtcReleaseGeometry(g);
    throw std::runtime_error("Embree: cannot allocate geometry buffers (" + device_error(I.device) + ")");
  }
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = float(mesh.vertices[i][k]);
  for (std::size_t i = 0; i < mesh.faces.size(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = mesh.faces[i][k];
  rtcCommitGeometry(g);
  rtcAttachGeometry(I.scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(I.scene);
  if (rtcGetDeviceError(I.device) != RTC_ERROR_NONE)
    throw std::runtime_error("Embree: scene build failed (" + device_error(I.device) + ")");
}

EmbreeScene::~EmbreeScene() = default;
EmbreeScene::EmbreeScene(EmbreeScene&&) noexcept = default;
EmbreeScene& EmbreeScene::operator=(EmbreeScene&&) noexcept = default;

const TriMesh& EmbreeScene::mesh() const { return impl_->mesh; }

ClosestHit EmbreeScene::closest_point(const Vec3d& p, double max_radius) const {
  PointQueryData d{&impl_->mesh, p, {}};
  if (std::isfinite(max_radius)) d.best.distance = max_radius;
  RTCPointQuery q;
  q.x = float(p[0]);
  q.y = float(p[1]);
  q.z = float(p[2]);
  q.time = 0;
  q.radius = std::isfinite(max_radius) ? std::nextafter(float(max_radius), std::numeric_limits<float>::infinity())
                                       : std::numeric_limits<float>::infinity();
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(impl_->scene, &q, &ctx, point_query_cb, &d);
  if (!d.best.found()) d.best.distance = std::numeric_limits<double>::infinity();
  return d.best;
}

RayHit EmbreeScene::intersect(const Ray& ray) const {
  RTCRayHit rh;
  fill_ray(rh.ray, ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(impl_->scene, &ctx, &rh);
  RayHit out;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  out.hit = true;
  out.t = rh.ray.tfar;
  out.face = rh.hit.primID;
  // Geometric normal in double from the mesh (Embree's Ng is the same direction, in float).
  const auto& f = impl_->mesh.faces[out.face];
  const auto& V = impl_->mesh.vertices;
  const Vec3d e1 = sub(V[f[1]], V[f[0]]), e2 = sub(V[f[2]], V[f[0]]);
  Vec3d n{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  const double l = std::sqrt(dot(n, n));
  if (l > 0) n = {n[0] / l, n[1] / l, n[2] / l};
  out.normal = n;
  out.point = axpy(out.t, ray.dir, ray.origin);
  return out;
}

int EmbreeScene::hit_count(const Ray& ray) const {
  CountContext c;
  rtcInitIntersectContext(&c.ctx);
  c.ctx.filter = count_filter;
  RTCRayHit rh;
  fill_ray(rh.ray, ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &c.ctx, &rh);
  // Sort by t; hits within eps of each other on the same side are one crossing (a ray
  // through a shared edge or vertex), an entering and a leaving hit there are two (a graze).
  int idx[CountContext::kMax];
  for (int i = 0; i < c.n; ++i) idx[i] = i;
  std::sort(idx, idx + c.n, [&](int a, int b) { return c.t[a] < c.t[b]; });
  const double dl = std::sqrt(dot(ray.dir, ray.dir));
  const double eps = 1e-6 * impl_->size / (dl > 0 ? dl : 1.0);
  int count = 0;
  int gs = 0;  // start of the current group of nearly coincident hits
  bool seen_in = false, seen_out = false;
  for (int q = 0; q <= c.n; ++q) {
    if (q == c.n || (q > gs && double(c.t[idx[q]]) - double(c.t[idx[gs]]) > eps + 8 * std::abs(double(c.t[idx[gs]])) * 1.2e-7)) {
      if (q > gs) count += int(seen_in) + int(seen_out);
      gs = q;
      seen_in = seen_out = false;
      if (q == c.n) break;
    }
    if (c.side[idx[q]] > 0) seen_out = true;
    else seen_in = true;
  }
  return count + c.overflow;
}

bool EmbreeScene::inside_by_rays(const Vec3d& p, int rays) const {
  if (rays < 1) rays = 1;
  int inside = 0;
  for (int i = 0; i < rays; ++i) {
    Ray r;
    r.origin = p;
    r.dir = vote_direction(i, rays);
    if (hit_count(r) % 2 == 1) ++inside;
  }
  return 2 * inside > rays;
}

std::vector<ClosestHit> EmbreeScene::closest_points(const std::vector<Vec3d>& pts, double max_radius) const {
  std::vector<ClosestHit> out(pts.size());
  Kokkos::parallel_for("embree_closest_points",
                       Kokkos::RangePolicy<Kokkos::DefaultHostExecutionSpace>(0, pts.size()),
                       [&](std::size_t i) { out[i] = closest_point(pts[i], max_radius); });
  Kokkos::fence();
  return out;
}

std::vector<RayHit> EmbreeScene::intersect(const std::vector<Ray>& rays) const {
  std::vector<RayHit> out(rays.size());
  Kokkos::parallel_for("embree_intersect", Kokkos::RangePolicy<Kokkos::DefaultHostExecutionSpace>(0, rays.size()),
                       [&](std::size_t i) { out[i] = intersect(rays[i]); });
  Kokkos::fence();
  return out;
}

std::vector<int> EmbreeScene::hit_counts(const std::vector<Ray>& rays) const {
  std::vector<int> out(rays.size());
  Kokkos::parallel_for("embree_hit_counts", Kokkos::RangePolicy<Kokkos::DefaultHostExecutionSpace>(0, rays.size()),
                       [&](std::size_t i) { out[i] = hit_count(rays[i]); });
  Kokkos::fence();
  return out;
}

}  // namespace splatsim::embree
