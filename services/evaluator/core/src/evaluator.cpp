#include "vantage/evaluator/evaluator.hpp"

#include <Eigen/Geometry>

#include <embree3/rtcore.h>
#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "vantage/sensor_sim/ray_caster.hpp"

namespace vantage::evaluator {
namespace {

// nanoflann adaptor over a span of points.
struct CloudAdaptor {
  std::span<const Eigen::Vector3f> pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][static_cast<Eigen::Index>(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3>;

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

std::vector<Eigen::Vector3d> fibonacci_sphere(int n) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<std::size_t>(n));
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    out.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return out;
}

}  // namespace

Expected<std::vector<std::uint8_t>> beneath(const geometry::TriangleMesh& mesh,
                                            std::span<const Eigen::Vector3d> points_world) {
  sensor_sim::RayCaster caster;
  if (auto ok = caster.add_static(mesh); !ok) {
    return fail(ok.error().code, "evaluator: the object's mesh for the test from beneath: " + ok.error().message);
  }
  std::vector<std::uint8_t> out;
  out.reserve(points_world.size());
  for (const Eigen::Vector3d& p : points_world)
    out.push_back(caster.cast(p.cast<float>(), Eigen::Vector3f::UnitZ(), 0.0f, std::numeric_limits<float>::max()).mesh >= 0);
  return out;
}

SurfaceSamples sample_surface(const geometry::TriangleMesh& mesh, int count, std::uint64_t seed) {
  SurfaceSamples out;
  std::vector<double> cumulative;
  cumulative.reserve(mesh.triangles.size());
  double total = 0.0;
  auto vertex = [&](int i) { return mesh.vertices[static_cast<std::size_t>(i)].cast<double>(); };
  for (const auto& t : mesh.triangles) {
    total += 0.5 * (vertex(t[1]) - vertex(t[0])).cross(vertex(t[2]) - vertex(t[0])).norm();
    cumulative.push_back(total);
  }
  if (!(total > 0.0) || count <= 0) return out;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  out.points.reserve(static_cast<std::size_t>(count));
  out.normals.reserve(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    const double r = uni(rng) * total;
    auto it = std::upper_bound(cumulative.begin(), cumulative.end(), r);
    if (it == cumulative.end()) --it;
    const auto& t = mesh.triangles[static_cast<std::size_t>(it - cumulative.begin())];
    const Eigen::Vector3d a = vertex(t[0]), b = vertex(t[1]), c = vertex(t[2]);
    // Uniform on the triangle: sqrt-warped barycentrics.
    const double s = std::sqrt(uni(rng)), u = uni(rng);
    const Eigen::Vector3d p = (1 - s) * a + s * (1 - u) * b + s * u * c;
    out.points.push_back(p.cast<float>());
    out.normals.push_back((b - a).cross(c - a).normalized().cast<float>());
  }
  return out;
}

std::vector<std::uint8_t> covered_mask(std::span<const Eigen::Vector3f> ground_truth,
                                       std::span<const Eigen::Vector3f> cloud, double radius_m) {
  std::vector<std::uint8_t> mask(ground_truth.size(), 0);
  if (cloud.empty()) return mask;
  CloudAdaptor adaptor{cloud};
  KdTree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const float r2 = static_cast<float>(radius_m * radius_m);
  for (std::size_t i = 0; i < ground_truth.size(); ++i) {
    std::uint32_t index = 0;
    float d2 = 0.0f;
    if (tree.knnSearch(ground_truth[i].data(), 1, &index, &d2) == 1 && d2 <= r2) mask[i] = 1;
  }
  return mask;
}

// ---- SurfaceDistance -----------------------------------------------------------------------------

struct SurfaceDistance::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  geometry::TriangleMesh mesh;

  struct Query {
    const Impl* self;
    double best2;
    Eigen::Vector3d best = Eigen::Vector3d::Zero();
  };

  static bool callback(RTCPointQueryFunctionArguments* args) {
    auto* q = static_cast<Query*>(args->userPtr);
    const auto& m = q->self->mesh;
    const auto& t = m.triangles[args->primID];
    const Eigen::Vector3d p(args->query->x, args->query->y, args->query->z);
    const Eigen::Vector3d c = closest_on_triangle(p, m.vertices[static_cast<std::size_t>(t[0])].cast<double>(),
                                                  m.vertices[static_cast<std::size_t>(t[1])].cast<double>(),
                                                  m.vertices[static_cast<std::size_t>(t[2])].cast<double>());
    const double d2 = (c - p).squaredNorm();
    if (d2 < q->best2) {
      q->best2 = d2;
      q->best = c;
      args->query->radius = static_cast<float>(std::sqrt(d2));
      return true;  // the search radius shrank
    }
    return false;
  }
  Query nearest(const Eigen::Vector3f& p) const;  // the nearest surface point (needs a mesh)
};

SurfaceDistance::SurfaceDistance(const geometry::TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  impl_->mesh = mesh;
  impl_->device = rtcNewDevice("threads=1,verbose=0");
  impl_->scene = rtcNewScene(impl_->device);
  if (!mesh.empty()) {
    RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), mesh.vertices.size()));
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      for (int k = 0; k < 3; ++k) v[3 * i + static_cast<std::size_t>(k)] = mesh.vertices[i][k];
    }
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                               3 * sizeof(unsigned), mesh.triangles.size()));
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k) idx[3 * i + static_cast<std::size_t>(k)] = static_cast<unsigned>(mesh.triangles[i][k]);
    }
    rtcCommitGeometry(g);
    rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(impl_->scene);
}

SurfaceDistance::~SurfaceDistance() {
  if (impl_) {
    rtcReleaseScene(impl_->scene);
    rtcReleaseDevice(impl_->device);
  }
}
SurfaceDistance::SurfaceDistance(SurfaceDistance&&) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&&) noexcept = default;

SurfaceDistance::Impl::Query SurfaceDistance::Impl::nearest(const Eigen::Vector3f& p) const {
  RTCPointQuery query;
  query.x = p.x();
  query.y = p.y();
  query.z = p.z();
  query.time = 0.0f;
  query.radius = std::numeric_limits<float>::infinity();
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  Query q{this, std::numeric_limits<double>::infinity()};
  rtcPointQuery(scene, &query, &context, &Impl::callback, &q);
  return q;
}

double SurfaceDistance::distance(const Eigen::Vector3f& p) const {
  if (impl_->mesh.empty()) return std::numeric_limits<double>::infinity();
  return std::sqrt(impl_->nearest(p).best2);
}

Eigen::Vector3f SurfaceDistance::closest(const Eigen::Vector3f& p) const {
  if (impl_->mesh.empty()) return p;
  return impl_->nearest(p).best.cast<float>();
}

Alignment align_to_surface(const SurfaceDistance& surface, std::span<const Eigen::Vector3f> cloud,
                           const AlignSettings& settings) {
  Alignment out;
  if (cloud.empty()) return out;
  const std::size_t stride = std::max<std::size_t>(1, cloud.size() / std::max<std::size_t>(1, settings.max_points));
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 0; i < cloud.size(); i += stride) points.push_back(cloud[i].cast<double>());
  geometry::Pose T = geometry::Pose::Identity();
  Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(points.size())), dst(3, static_cast<Eigen::Index>(points.size()));
  for (int it = 0; it < settings.max_iterations; ++it) {
    Eigen::Index n = 0;
    for (const auto& p : points) {
      const Eigen::Vector3d q = T * p;
      const Eigen::Vector3d c = surface.closest(q.cast<float>()).cast<double>();
      if ((c - q).norm() > settings.inlier_m) continue;
      src.col(n) = q;
      dst.col(n) = c;
      ++n;
    }
    out.iterations = it + 1;
    out.inliers = static_cast<std::size_t>(n);
    if (n < 3) break;
    const Eigen::Matrix4d step = Eigen::umeyama(src.leftCols(n), dst.leftCols(n), false);
    geometry::Pose S(step);
    T = S * T;
    if (S.translation().norm() + Eigen::AngleAxisd(S.linear()).angle() * settings.inlier_m < settings.tolerance_m) break;
  }
  out.T_truth_model = T;
  out.translation_m = T.translation().norm();
  out.rotation_rad = Eigen::AngleAxisd(T.linear()).angle();
  return out;
}

Accuracy accuracy(const SurfaceDistance& surface, std::span<const Eigen::Vector3f> cloud) {
  Accuracy a;
  if (cloud.empty()) return a;
  std::vector<double> d;
  d.reserve(cloud.size());
  for (const auto& p : cloud) d.push_back(surface.distance(p));
  a.count = d.size();
  double sum = 0.0;
  for (double x : d) sum += x;
  a.mean_m = sum / static_cast<double>(d.size());
  const std::size_t k = std::min(d.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(d.size()))) - 1);
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(k), d.end());
  a.p95_m = d[k];
  a.max_m = *std::max_element(d.begin(), d.end());
  a.far_fraction = static_cast<double>(std::count_if(d.begin(), d.end(), [](double x) { return x > 0.005; })) /
                   static_cast<double>(d.size());
  return a;
}

// ---- scannable -----------------------------------------------------------------------------------

namespace {

/// A place the sensor could be, with the gazes the arm can take there.
struct Viewpoint {
  Eigen::Vector3f position;
  std::vector<Eigen::Vector3f> gazes;  // unit gaze directions the arm can take here
};

/// The viewpoints on spheres about the ROI that lie in the workspace, outside every body, with at
/// least one reachable gaze at the ROI's centre or a point beside it.
std::vector<Viewpoint> scannable_viewpoints(const sensor_sim::RayCaster& caster, const scene::SceneSetup& setup,
                                            const ScannableSettings& settings, const ReachabilityFn& reachable,
                                            ScannableResult& result) {
  const Eigen::Vector3d c = setup.roi.center_m;
  const double roi_r = setup.roi.radius_m;
  const auto dirs = fibonacci_sphere(settings.directions_per_sphere);
  const std::array<Eigen::Vector3d, 3> probes = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.48, 0.6, -0.64),
                                                 Eigen::Vector3d(-0.8, 0.36, 0.48)};
  std::vector<Eigen::Vector3d> gaze_targets = {c};
  for (int k = 0; k < 3; ++k) {
    for (double s : {-1.0, 1.0}) {
      Eigen::Vector3d t = c;
      t[k] += s * settings.gaze_offset_fraction * roi_r;
      gaze_targets.push_back(t);
    }
  }
  std::vector<Viewpoint> viewpoints;
  for (double standoff : settings.standoffs_m) {
    const double radius = roi_r + standoff;
    for (const auto& d : dirs) {
      ++result.viewpoints_total;
      const Eigen::Vector3d p = c + radius * d;
      if (!setup.workspace.contains(p)) continue;
      // Inside a closed body: odd crossings along most probe directions.
      int inside = 0;
      for (const auto& probe : probes) {
        inside += caster.count_crossings(p.cast<float>(), probe.normalized().cast<float>(), 100.0f) % 2;
      }
      if (inside >= 2) continue;
      ++result.viewpoints_free;
      Viewpoint vp;
      vp.position = p.cast<float>();
      for (const auto& t : gaze_targets) {
        const Eigen::Vector3d g = (t - p).normalized();
        if (!reachable || reachable(geometry::look_along(p, g, 0.0))) vp.gazes.push_back(g.cast<float>());
      }
      if (vp.gazes.empty()) continue;
      ++result.viewpoints_reachable;
      viewpoints.push_back(std::move(vp));
    }
  }
  return viewpoints;
}

}  // namespace

Expected<ScannableResult> scannable_mask(const SurfaceSamples& gt, const scene::SceneWorld& world,
                                         const scene::SceneSetup& setup, const ScannableSettings& settings,
                                         const ReachabilityFn& reachable) {
  ScannableResult result;
  result.mask.assign(gt.points.size(), 0);
  sensor_sim::RayCaster caster;
  if (auto ok = caster.add_static(world.object.mesh_world); !ok) {
    return fail(ok.error().code, "evaluator: the object's mesh for the scannable surface: " + ok.error().message);
  }
  for (std::size_t k = 0; k < world.obstacles.size(); ++k) {
    if (auto ok = caster.add_static(world.obstacles[k].mesh_world); !ok) {
      return fail(ok.error().code, "evaluator: obstacle " + std::to_string(k) + "'s mesh for the scannable surface: " +
                                       ok.error().message);
    }
  }
  const std::vector<Viewpoint> viewpoints = scannable_viewpoints(caster, setup, settings, reachable, result);

  const auto& spec = setup.sensor.spec;
  const float cos_breakdown = static_cast<float>(std::cos(spec.breakdown_angle_rad));
  const float cos_half_fov = static_cast<float>(std::cos(spec.fov_rad / 2));
  const float min_r = static_cast<float>(spec.min_range_m), max_r = static_cast<float>(spec.max_range_m);
  const float margin = static_cast<float>(settings.surface_margin_m);
  for (std::size_t i = 0; i < gt.points.size(); ++i) {
    const Eigen::Vector3f& x = gt.points[i];
    const Eigen::Vector3f& n = gt.normals[i];
    for (const auto& vp : viewpoints) {
      const Eigen::Vector3f v = x - vp.position;
      const float dist = v.norm();
      if (dist < min_r || dist > max_r) continue;
      const Eigen::Vector3f u = v / dist;
      const float facing = -n.dot(u);  // > 0: the normal points towards the viewpoint
      if ((settings.two_sided ? std::abs(facing) : facing) < cos_breakdown) continue;
      // Without a reachability model any orientation will do, so the cone never excludes a point.
      if (reachable) {
        bool in_view = false;
        for (const auto& g : vp.gazes) in_view = in_view || g.dot(u) >= cos_half_fov;
        if (!in_view) continue;
      }
      if (!caster.segment_clear(vp.position, x, margin)) continue;
      result.mask[i] = 1;
      break;
    }
  }
  return result;
}

// ---- Evaluator -----------------------------------------------------------------------------------

Evaluator::Evaluator(const scene::Scene& scene, const EvaluatorSettings& settings)
    : settings_(settings),
      samples_(sample_surface(scene.world.object.mesh_world, settings.samples, settings.seed)),
      surface_(scene.world.object.mesh_world) {
  // Meshes wound inwards (negative signed volume) would make every point face away from every
  // viewpoint: turn their normals outwards.
  const auto& m = scene.world.object.mesh_world;
  double volume = 0.0;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = m.vertices[static_cast<std::size_t>(t[0])].cast<double>();
    const Eigen::Vector3d b = m.vertices[static_cast<std::size_t>(t[1])].cast<double>();
    const Eigen::Vector3d c = m.vertices[static_cast<std::size_t>(t[2])].cast<double>();
    volume += a.dot(b.cross(c)) / 6.0;
  }
  if (volume < 0.0) {
    for (auto& n : samples_.normals) n = -n;
  }
}

Expected<Evaluator> Evaluator::create(const scene::Scene& scene, const EvaluatorSettings& settings,
                                      const ReachabilityFn& reachable) {
  Evaluator e(scene, settings);
  if (!settings.compute_scannable) {
    e.scannable_.mask.assign(e.samples_.points.size(), 1);
    return e;
  }
  auto scannable = scannable_mask(e.samples_, scene.world, scene.setup, settings.scannable, reachable);
  if (!scannable) return std::unexpected(std::move(scannable.error()));
  e.scannable_ = std::move(*scannable);
  return e;
}

Evaluator::~Evaluator() = default;
Evaluator::Evaluator(Evaluator&&) noexcept = default;
Evaluator& Evaluator::operator=(Evaluator&&) noexcept = default;

std::pair<Alignment, Report> Evaluator::evaluate_registered(std::span<const Eigen::Vector3f> cloud) const {
  const Alignment a = align_to_surface(surface_, cloud);
  std::vector<Eigen::Vector3f> moved;
  moved.reserve(cloud.size());
  const Eigen::Isometry3f T = a.T_truth_model.cast<float>();
  for (const auto& p : cloud) moved.push_back(T * p);
  return {a, evaluate(moved)};
}

Report Evaluator::evaluate(std::span<const Eigen::Vector3f> cloud) const {
  Report r;
  r.cloud_points = cloud.size();
  r.ground_truth_points = static_cast<int>(samples_.points.size());
  r.covered = covered_mask(samples_.points, cloud, settings_.coverage_radius_m);
  const auto& covered = r.covered;
  int n_cov = 0, n_scan = 0, n_scan_cov = 0, n_under = 0, n_under_cov = 0;
  for (std::size_t i = 0; i < covered.size(); ++i) {
    n_cov += covered[i];
    n_scan += scannable_.mask[i];
    n_scan_cov += covered[i] && scannable_.mask[i];
    const bool under = samples_.normals[i].z() < -0.7f && (!settings_.compute_scannable || scannable_.mask[i]);
    n_under += under;
    n_under_cov += under && covered[i];
  }
  r.underside_points = n_under;
  r.underside_coverage = n_under > 0 ? static_cast<double>(n_under_cov) / n_under : 0.0;
  const double n = std::max<std::size_t>(1, covered.size());
  r.coverage = n_cov / n;
  r.scannable_points = n_scan;
  r.scannable_fraction = n_scan / n;
  r.scannable_coverage = n_scan > 0 ? static_cast<double>(n_scan_cov) / n_scan : 0.0;
  r.accuracy = accuracy(surface_, cloud);
  return r;
}

}  // namespace vantage::evaluator
