#include "vantage/nbv/normals.hpp"

#include <Eigen/Eigenvalues>
#include <nanoflann.hpp>

namespace vantage::nbv {

namespace {
struct Cloud {
  std::vector<Eigen::Vector3f> pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const { return pts[i][static_cast<Eigen::Index>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud, 3, std::uint32_t>;
}  // namespace

struct PointIndex::Impl {
  Cloud cloud;
  std::unique_ptr<Tree> tree;
};

PointIndex::PointIndex(std::vector<Eigen::Vector3f> points) : impl_(std::make_unique<Impl>()) {
  std::erase_if(points, [](const Eigen::Vector3f& p) { return !p.allFinite(); });
  impl_->cloud.pts = std::move(points);
  impl_->tree = std::make_unique<Tree>(3, impl_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  if (!impl_->cloud.pts.empty()) impl_->tree->buildIndex();
}
PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&&) noexcept = default;

std::size_t PointIndex::size() const { return impl_->cloud.pts.size(); }
const std::vector<Eigen::Vector3f>& PointIndex::points() const { return impl_->cloud.pts; }

void PointIndex::radius(const Eigen::Vector3f& q, float radius_m, std::vector<std::uint32_t>& out) const {
  out.clear();
  if (impl_->cloud.pts.empty()) return;
  std::vector<std::pair<std::uint32_t, float>> found;
  nanoflann::SearchParams params;
  params.sorted = false;
  impl_->tree->radiusSearch(q.data(), radius_m * radius_m, found, params);  // L2_Simple: squared radius
  out.reserve(found.size());
  for (const auto& f : found) out.push_back(f.first);
}

Eigen::Vector3d pca_normal(std::span<const Eigen::Vector3f> points) {
  if (points.size() < 3) return Eigen::Vector3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p.cast<double>();
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d d = p.cast<double>() - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  if (es.info() != Eigen::Success) return Eigen::Vector3d::Zero();
  // a degenerate (collinear) neighbourhood leaves the normal undetermined
  if (es.eigenvalues()(1) <= 1e-12 * std::max(1.0, es.eigenvalues()(2))) return Eigen::Vector3d::Zero();
  return es.eigenvectors().col(0).normalized();
}

NormalStats estimate_normals(std::span<Target> targets, const PointIndex& model, const NormalSettings& settings) {
  NormalStats stats;
  std::vector<Eigen::Vector3f> target_pts;
  target_pts.reserve(targets.size());
  for (const Target& t : targets) target_pts.push_back(t.position_m.cast<float>());
  const PointIndex target_index(target_pts);
  const float r = static_cast<float>(settings.radius_m);
  std::vector<std::uint32_t> idx, idx2;
  std::vector<Eigen::Vector3f> nb;
  for (Target& t : targets) {
    const Eigen::Vector3d to_sensor = (t.sensor_origin_m - t.surface_m).normalized();
    nb.clear();
    model.radius(t.position_m.cast<float>(), r, idx);
    for (auto i : idx) nb.push_back(model.points()[i]);
    if (t.kind == TargetKind::kNearEdge) {
      target_index.radius(t.position_m.cast<float>(), r, idx2);
      for (auto i : idx2) nb.push_back(target_index.points()[i]);
    }
    Eigen::Vector3d n = static_cast<int>(nb.size()) >= settings.min_neighbors ? pca_normal(nb) : Eigen::Vector3d::Zero();
    if (n.isZero() || !n.allFinite()) {
      t.normal = to_sensor.allFinite() ? to_sensor : Eigen::Vector3d::UnitZ();
      t.normal_from_pca = false;
      ++stats.fallback;
      continue;
    }
    Eigen::Vector3d ref = to_sensor;
    if (t.kind == TargetKind::kNearEdge) {
      // the occluding surface's outward normal at P_b1 orients the fitted plane's normal
      std::vector<Eigen::Vector3f> seen;
      model.radius(t.surface_m.cast<float>(), r, idx2);
      for (auto i : idx2) seen.push_back(model.points()[i]);
      Eigen::Vector3d ns = static_cast<int>(seen.size()) >= settings.min_neighbors ? pca_normal(seen) : Eigen::Vector3d::Zero();
      if (!ns.isZero()) ref = ns.dot(to_sensor) >= 0.0 ? ns : -ns;
    }
    t.normal = n.dot(ref) >= 0.0 ? n : -n;
    t.normal_from_pca = true;
    ++stats.pca;
  }
  return stats;
}

}  // namespace vantage::nbv
