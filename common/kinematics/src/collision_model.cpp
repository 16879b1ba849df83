#include "vantage/kinematics/collision_model.hpp"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "shapes.hpp"
#include "vantage/kinematics/fcl_mesh.hpp"

namespace vantage::kinematics {

using geometry::Pose;
using Bvh = FclMesh;

std::shared_ptr<FclMesh> make_fcl_mesh(const geometry::TriangleMesh& mesh) {
  auto m = std::make_shared<FclMesh>();
  std::vector<fcl::Vector3d> v;
  v.reserve(mesh.vertices.size());
  for (const auto& p : mesh.vertices) v.emplace_back(p.cast<double>());
  std::vector<fcl::Triangle> t;
  t.reserve(mesh.triangles.size());
  for (const auto& f : mesh.triangles) {
    t.emplace_back(static_cast<std::size_t>(f[0]), static_cast<std::size_t>(f[1]), static_cast<std::size_t>(f[2]));
  }
  m->beginModel(static_cast<int>(t.size()), static_cast<int>(v.size()));
  m->addSubModel(v, t);
  m->endModel();
  return m;
}

struct RobotCollisionModel::Impl {
  ArmModel arm;
  SphereModelSettings settings;
  std::vector<LinkSphere> spheres;  // exported: padded, base only if asked
  std::vector<LinkSphere> tight;    // every frame, no padding: a sound prefilter for the mesh checks
  std::array<std::size_t, ArmModel::kNumFrames> tight_first{}, tight_count{};
  std::array<std::shared_ptr<Bvh>, ArmModel::kNumFrames> bvh;
  std::array<Eigen::Vector3d, ArmModel::kNumFrames> bound_center;  // bounding sphere per frame, frame coordinates
  std::array<double, ArmModel::kNumFrames> bound_radius{};
  std::vector<FramePair> checked, allowed;
  Joints lever = Joints::Zero();

  // For costly pairs whose relative pose depends on one joint (after revolving the farther body
  // about its own joint axis when two joints lie between): the mesh distance over a grid of that
  // joint's angle. distance(grid) > lever * |q - grid| proves the pair apart without FCL.
  struct PairTable {
    int joint = -1;
    double lever_m = 0.0;
    std::vector<float> distance_m;  // over [-pi, pi) in equal steps
  };
  std::vector<PairTable> tables;  // parallel to `checked`; joint < 0: none

  explicit Impl(const ArmModel& a, const SphereModelSettings& s) : arm(a), settings(s) {}
};

namespace {

// Points such that every point of every triangle lies within `spacing` of one of them.
std::vector<Eigen::Vector3d> surface_samples(const geometry::TriangleMesh& mesh, double spacing) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : mesh.vertices) out.push_back(p.cast<double>());
  for (const auto& f : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[static_cast<std::size_t>(f[0])].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[static_cast<std::size_t>(f[1])].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[static_cast<std::size_t>(f[2])].cast<double>();
    const double e = std::max({(a - b).norm(), (b - c).norm(), (c - a).norm()});
    const int n = std::max(1, static_cast<int>(std::ceil(e / spacing)));
    if (n == 1) continue;  // the vertices already are within one edge of every point
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; j <= n - i; ++j) {
        const double u = static_cast<double>(i) / n, v = static_cast<double>(j) / n;
        out.push_back(a + u * (b - a) + v * (c - a));
      }
    }
  }
  return out;
}

// Splits the samples into slabs along their principal axis; one sphere per slab covering all its
// samples, plus the sampling bound and the padding.
void cover(const std::vector<Eigen::Vector3d>& pts, int frame, const SphereModelSettings& s, double spacing,
           std::vector<LinkSphere>& out) {
  if (pts.empty()) return;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Eigen::Matrix3d E = es.eigenvectors();  // columns ascending; col(2) is the long axis
  Eigen::AlignedBox3d extent;
  double rc = 0.0;
  for (const auto& p : pts) {
    const Eigen::Vector3d l = E.transpose() * (p - mean);
    extent.extend(l);
    rc = std::max(rc, std::hypot(l.x(), l.y()));
  }
  const Eigen::Vector3d ext = extent.sizes();
  const double R = s.max_sphere_radius_m;
  const int max_n = std::max(1, s.max_spheres_per_link);
  // Slender links: slabs along the long axis. Thick links: a grid over the principal axes, as
  // fine as the sphere budget allows (slabs alone would leave the cross-section's radius).
  std::array<int, 3> cells = {1, 1, 1};
  if (rc < R) {
    cells[2] = std::clamp(static_cast<int>(std::ceil(ext.z() / (2.0 * std::sqrt(R * R - rc * rc)))), 1, max_n);
  } else {
    for (double cell = ext.maxCoeff() / max_n; cell < 1e3; cell *= 1.05) {
      std::array<int, 3> c{};
      long total = 1;
      for (int i = 0; i < 3; ++i) {
        c[static_cast<std::size_t>(i)] = std::max(1, static_cast<int>(std::ceil(ext[i] / cell - 1e-9)));
        total *= c[static_cast<std::size_t>(i)];
      }
      if (total <= max_n) {
        cells = c;
        break;
      }
    }
  }
  const int n = cells[0] * cells[1] * cells[2];
  std::vector<Eigen::AlignedBox3d> boxes(static_cast<std::size_t>(n));
  std::vector<int> slab(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d l = E.transpose() * (pts[i] - mean);
    int k = 0;
    for (int a = 2; a >= 0; --a) {
      const int na = cells[static_cast<std::size_t>(a)];
      const double u = ext[a] > 0 ? (l[a] - extent.min()[a]) / ext[a] : 0.0;
      k = k * na + std::clamp(static_cast<int>(u * na), 0, na - 1);
    }
    slab[i] = k;
    boxes[static_cast<std::size_t>(k)].extend(l);
  }
  std::vector<Eigen::Vector3d> centers(static_cast<std::size_t>(n));
  std::vector<double> radii(static_cast<std::size_t>(n), -1.0);
  for (int k = 0; k < n; ++k) {
    if (!boxes[static_cast<std::size_t>(k)].isEmpty()) {
      centers[static_cast<std::size_t>(k)] = mean + E * boxes[static_cast<std::size_t>(k)].center();
    }
  }
  for (std::size_t i = 0; i < pts.size(); ++i) {
    auto k = static_cast<std::size_t>(slab[i]);
    radii[k] = std::max(radii[k], (pts[i] - centers[k]).norm());
  }
  for (int k = 0; k < n; ++k) {
    if (radii[static_cast<std::size_t>(k)] < 0) continue;
    out.push_back(LinkSphere{frame, centers[static_cast<std::size_t>(k)], radii[static_cast<std::size_t>(k)] + spacing + s.padding_m});
  }
}

using TightCenters = std::vector<Eigen::Vector3d>;

void tight_centers(const RobotCollisionModel::Impl& m, const ArmModel::FramePoses& T, TightCenters& out) {
  out.resize(m.tight.size());
  for (std::size_t i = 0; i < m.tight.size(); ++i) out[i] = T[static_cast<std::size_t>(m.tight[i].frame)] * m.tight[i].center_link_m;
}

bool table_proves_apart(const RobotCollisionModel::Impl::PairTable& t, const Joints& q, double margin_m = 0.0) {
  if (t.joint < 0) return false;
  const double x = std::remainder(q[t.joint], 2.0 * std::numbers::pi);
  const auto n = static_cast<double>(t.distance_m.size());
  const double step = 2.0 * std::numbers::pi / n;
  const double u = (x + std::numbers::pi) / step;
  const double k = std::round(u);
  const auto idx = static_cast<std::size_t>(k >= n ? k - n : k);
  return t.distance_m[idx] > t.lever_m * std::abs(u - k) * step + margin_m + 1e-6;
}

// Frames a and b intersect, or (margin_m > 0) come closer than margin_m.
bool pair_collides(const RobotCollisionModel::Impl& m, const ArmModel::FramePoses& T, const TightCenters& c, int a, int b,
                   const RobotCollisionModel::Impl::PairTable* table = nullptr, const Joints* q = nullptr,
                   double margin_m = 0.0) {
  const auto ia = static_cast<std::size_t>(a), ib = static_cast<std::size_t>(b);
  const double d = (T[ia] * m.bound_center[ia] - T[ib] * m.bound_center[ib]).norm();
  if (d > m.bound_radius[ia] + m.bound_radius[ib] + margin_m) return false;
  if (table && q && table_proves_apart(*table, *q, margin_m)) return false;
  // The tight spheres cover each mesh: when no sphere of a meets one of b, the meshes are apart.
  bool overlap = false;
  for (std::size_t i = m.tight_first[ia]; i < m.tight_first[ia] + m.tight_count[ia] && !overlap; ++i) {
    for (std::size_t j = m.tight_first[ib]; j < m.tight_first[ib] + m.tight_count[ib]; ++j) {
      const double r = m.tight[i].radius_m + m.tight[j].radius_m + margin_m;
      if ((c[i] - c[j]).squaredNorm() <= r * r) {
        overlap = true;
        break;
      }
    }
  }
  if (!overlap) return false;
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  const fcl::Transform3d Ta(T[ia].matrix()), Tb(T[ib].matrix());
  fcl::collide(m.bvh[ia].get(), Ta, m.bvh[ib].get(), Tb, req, res);
  if (res.isCollision() || margin_m <= 0.0) return res.isCollision();
  fcl::DistanceRequestd dreq;
  fcl::DistanceResultd dres;
  fcl::distance(m.bvh[ia].get(), Ta, m.bvh[ib].get(), Tb, dreq, dres);
  return dres.min_distance < margin_m;
}

// Body b (frame c's coordinates) revolved about the axis `u` through frame c's origin: stacked
// cylinders whose radius per 2 mm slice is the largest radius of any triangle reaching into the
// slice (a point's distance from a line is convex, so a triangle's maximum is at a vertex).
geometry::TriangleMesh revolve(const geometry::TriangleMesh& mesh, const Eigen::Vector3d& u) {
  constexpr double kSlice = 0.002;
  double hmin = 1e300, hmax = -1e300;
  for (const auto& v : mesh.vertices) {
    const double h = v.cast<double>().dot(u);
    hmin = std::min(hmin, h);
    hmax = std::max(hmax, h);
  }
  const int n = std::max(1, static_cast<int>(std::ceil((hmax - hmin) / kSlice)));
  std::vector<double> radius(static_cast<std::size_t>(n), 0.0);
  for (const auto& t : mesh.triangles) {
    double lo = 1e300, hi = -1e300, r = 0.0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v = mesh.vertices[static_cast<std::size_t>(t[k])].cast<double>();
      const double h = v.dot(u);
      lo = std::min(lo, h);
      hi = std::max(hi, h);
      r = std::max(r, (v - h * u).norm());
    }
    const int a = std::clamp(static_cast<int>((lo - hmin) / kSlice), 0, n - 1);
    const int b = std::clamp(static_cast<int>((hi - hmin) / kSlice), 0, n - 1);
    for (int s = a; s <= b; ++s) radius[static_cast<std::size_t>(s)] = std::max(radius[static_cast<std::size_t>(s)], r);
  }
  Pose R = Pose::Identity();
  R.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), u).toRotationMatrix();
  geometry::TriangleMesh out;
  for (int s = 0; s < n; ++s) {
    if (radius[static_cast<std::size_t>(s)] <= 0.0) continue;
    Pose T = R;
    T.translation() = (hmin + (s + 0.5) * kSlice) * u;
    out.append(detail::cylinder_mesh(radius[static_cast<std::size_t>(s)] + 1e-5, kSlice + 1e-5, 24).transformed(T));
  }
  return out;
}

void build_pair_tables(RobotCollisionModel::Impl& m) {
  using PairTable = RobotCollisionModel::Impl::PairTable;
  const ArmModel& arm = m.arm;
  m.tables.assign(m.checked.size(), PairTable{});
  std::mt19937_64 rng(7);
  std::vector<Joints> samples(16);
  for (auto& q : samples) {
    for (int i = 0; i < 6; ++i) {
      q[i] = std::uniform_real_distribution<double>(arm.limits().lower_rad[i], arm.limits().upper_rad[i])(rng);
    }
  }
  constexpr int kGrid = 180;  // 2 degrees
  for (std::size_t p = 0; p < m.checked.size(); ++p) {
    const int a = m.checked[p].a, b = m.checked[p].b;
    const int c = std::min(b, 6);  // the moving frame that carries b
    const int between = c - a;
    if (between < 1 || between > 2) continue;
    // Only where the mesh check is costly (near-contact pairs with fine meshes).
    double cost_us = 0.0;
    for (const auto& q : samples) {
      ArmModel::FramePoses T;
      arm.link_poses(q, T);
      const auto t0 = std::chrono::steady_clock::now();
      fcl::CollisionRequestd req;
      fcl::CollisionResultd res;
      fcl::collide(m.bvh[static_cast<std::size_t>(a)].get(), fcl::Transform3d(T[static_cast<std::size_t>(a)].matrix()),
                   m.bvh[static_cast<std::size_t>(b)].get(), fcl::Transform3d(T[static_cast<std::size_t>(b)].matrix()), req, res);
      cost_us += std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    }
    if (cost_us / static_cast<double>(samples.size()) < 20.0) continue;
    geometry::TriangleMesh body = arm.shape(b).mesh;
    if (b == ArmModel::kSensorFrame) body = body.transformed(arm.mount().T_flange_sensor);
    if (between == 2) body = revolve(body, arm.joint_axis(c - 1));
    double lever = 0.0;
    for (const auto& v : body.vertices) lever = std::max(lever, static_cast<double>(v.norm()));
    if (between == 2) lever += arm.T_parent_joint(c - 1).translation().norm();
    const auto moving = make_fcl_mesh(body);
    PairTable t;
    t.joint = a;
    t.lever_m = lever;
    t.distance_m.resize(kGrid);
    for (int k = 0; k < kGrid; ++k) {
      const double g = -std::numbers::pi + 2.0 * std::numbers::pi * k / kGrid;
      Pose T = arm.T_parent_joint(a) * Eigen::AngleAxisd(g, arm.joint_axis(a));
      if (between == 2) T = T * arm.T_parent_joint(a + 1);
      fcl::DistanceRequestd req;
      fcl::DistanceResultd res;
      fcl::distance(m.bvh[static_cast<std::size_t>(a)].get(), fcl::Transform3d::Identity(), moving.get(),
                    fcl::Transform3d(T.matrix()), req, res);
      t.distance_m[static_cast<std::size_t>(k)] = static_cast<float>(std::max(0.0, res.min_distance) * 0.999);
    }
    m.tables[p] = std::move(t);
  }
}

}  // namespace

RobotCollisionModel::RobotCollisionModel(const ArmModel& arm, const SphereModelSettings& settings)
    : impl_(std::make_unique<Impl>(arm, settings)) {
  Impl& m = *impl_;
  const double spacing = std::max(1e-4, settings.sample_spacing_m);
  std::array<double, ArmModel::kNumFrames> extent{};  // farthest geometry (incl. spheres) from the frame origin
  for (int f = 0; f < ArmModel::kNumFrames; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    const auto& mesh = arm.shape(f).mesh;
    if (mesh.empty()) continue;
    m.bvh[fi] = make_fcl_mesh(mesh);
    const Eigen::AlignedBox3f bb = mesh.bounds();
    m.bound_center[fi] = bb.center().cast<double>();
    double r = 0.0;
    for (const auto& v : mesh.vertices) {
      r = std::max(r, (v.cast<double>() - m.bound_center[fi]).norm());
      extent[fi] = std::max(extent[fi], static_cast<double>(v.norm()));
    }
    m.bound_radius[fi] = r + 1e-6;
    SphereModelSettings tight_settings = settings;
    tight_settings.padding_m = 0.0;
    m.tight_first[fi] = m.tight.size();
    cover(surface_samples(mesh, spacing), f, tight_settings, spacing, m.tight);
    m.tight_count[fi] = m.tight.size() - m.tight_first[fi];
    if (f == 0 && !settings.include_base) continue;
    for (std::size_t s = m.tight_first[fi]; s < m.tight.size(); ++s) {
      LinkSphere padded = m.tight[s];
      padded.radius_m += settings.padding_m;
      m.spheres.push_back(padded);
      extent[fi] = std::max(extent[fi], padded.center_link_m.norm() + padded.radius_m);
    }
  }

  // Self-collision pairs: non-adjacent frames; pairs touching at home are allowed (built that way).
  ArmModel::FramePoses T;
  arm.link_poses(arm.home(), T);
  TightCenters centers;
  tight_centers(m, T, centers);
  auto adjacent = [](int a, int b) { return b - a == 1; };  // frames a < b; sensor (7) follows the flange (6)
  for (int a = 0; a < ArmModel::kNumFrames; ++a) {
    for (int b = a + 1; b < ArmModel::kNumFrames; ++b) {
      if (!m.bvh[static_cast<std::size_t>(a)] || !m.bvh[static_cast<std::size_t>(b)]) continue;
      if (adjacent(a, b)) {
        m.allowed.push_back({a, b});
      } else if (pair_collides(m, T, centers, a, b)) {
        m.allowed.push_back({a, b});
      } else {
        m.checked.push_back({a, b});
      }
    }
  }

  m.tables.assign(m.checked.size(), Impl::PairTable{});
  if (settings.self_collision_tables) build_pair_tables(m);

  // Lever arms: joint j turns frames j+1..7; the origin of frame j+1 lies on axis j, so the distance
  // of any downstream point from that origin (chain of fixed link offsets + local extent) bounds its
  // distance from the axis in every configuration.
  for (int j = 0; j < 6; ++j) {
    double best = 0.0;
    double chain = 0.0;  // distance from frame j+1's origin to frame k's origin, bounded by the sum of offsets
    for (int k = j + 1; k <= 6; ++k) {
      if (k > j + 1) chain += arm.T_parent_joint(k - 1).translation().norm();
      best = std::max(best, chain + extent[static_cast<std::size_t>(k)]);
    }
    const auto& Tfs = arm.mount().T_flange_sensor;
    const double sensor_extent = Tfs.translation().norm() + extent[ArmModel::kSensorFrame];
    best = std::max(best, chain + sensor_extent);
    m.lever[j] = best;
  }
}

RobotCollisionModel::RobotCollisionModel(RobotCollisionModel&&) noexcept = default;
RobotCollisionModel& RobotCollisionModel::operator=(RobotCollisionModel&&) noexcept = default;
RobotCollisionModel::~RobotCollisionModel() = default;

const ArmModel& RobotCollisionModel::arm() const { return impl_->arm; }
const SphereModelSettings& RobotCollisionModel::settings() const { return impl_->settings; }
std::span<const LinkSphere> RobotCollisionModel::link_spheres() const { return impl_->spheres; }
const std::vector<FramePair>& RobotCollisionModel::checked_pairs() const { return impl_->checked; }
const std::vector<FramePair>& RobotCollisionModel::allowed_pairs() const { return impl_->allowed; }
const Joints& RobotCollisionModel::lever_arms_m() const { return impl_->lever; }

void RobotCollisionModel::spheres(const Joints& q, std::vector<Sphere>& out) const {
  ArmModel::FramePoses T;
  impl_->arm.link_poses(q, T);
  out.resize(impl_->spheres.size());
  for (std::size_t i = 0; i < impl_->spheres.size(); ++i) {
    const LinkSphere& s = impl_->spheres[i];
    out[i].center_m = T[static_cast<std::size_t>(s.frame)] * s.center_link_m;
    out[i].radius_m = s.radius_m;
  }
}

std::vector<Sphere> RobotCollisionModel::base_sweep(const Joints& q, double step_m) const {
  if (!(step_m > 0.0)) throw std::invalid_argument("base_sweep: step_m must be positive");
  const JointLimits& limits = impl_->arm.limits();
  std::vector<Sphere> at;
  spheres(q, at);
  // How far a frame-1 sphere centre moves per radian of joint 1: at most its distance from the
  // frame's origin, which lies on the joint axis (URDF joint frames do).
  ArmModel::FramePoses T;
  impl_->arm.link_poses(q, T);
  double lever = 0.0;
  for (std::size_t i = 0; i < impl_->spheres.size(); ++i)
    if (impl_->spheres[i].frame == 1) lever = std::max(lever, (at[i].center_m - T[1].translation()).norm());
  const double range = limits.upper_rad[0] - limits.lower_rad[0];
  const int samples = 1 + static_cast<int>(std::ceil(range * lever / step_m));
  std::vector<Sphere> out;
  Joints qs = q;
  for (int k = 0; k <= samples; ++k) {
    qs[0] = limits.lower_rad[0] + range * k / samples;
    spheres(qs, at);
    for (std::size_t i = 0; i < impl_->spheres.size(); ++i)
      if (impl_->spheres[i].frame == 1) out.push_back(at[i]);
  }
  return out;
}

bool RobotCollisionModel::self_collision(const Joints& q, double margin_m) const {
  ArmModel::FramePoses T;
  impl_->arm.link_poses(q, T);
  thread_local TightCenters centers;
  tight_centers(*impl_, T, centers);
  for (std::size_t i = 0; i < impl_->checked.size(); ++i) {
    const auto& p = impl_->checked[i];
    if (pair_collides(*impl_, T, centers, p.a, p.b, &impl_->tables[i], &q, margin_m)) return true;
  }
  return false;
}

std::vector<FramePair> RobotCollisionModel::self_collision_pairs(const Joints& q) const {
  ArmModel::FramePoses T;
  impl_->arm.link_poses(q, T);
  TightCenters centers;
  tight_centers(*impl_, T, centers);
  std::vector<FramePair> out;
  for (std::size_t i = 0; i < impl_->checked.size(); ++i) {
    const auto& p = impl_->checked[i];
    if (pair_collides(*impl_, T, centers, p.a, p.b, &impl_->tables[i], &q)) out.push_back(p);
  }
  return out;
}

double RobotCollisionModel::max_displacement_m(const Joints& qa, const Joints& qb) const {
  return (qb - qa).cwiseAbs().dot(impl_->lever);
}

}  // namespace vantage::kinematics
