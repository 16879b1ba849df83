#include "vantage/registration/icp.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace vantage::registration {

namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

struct Accum {
  Mat6 H = Mat6::Zero();   // robust-weighted, for the step
  Vec6 g = Vec6::Zero();
  Mat6 H_geo = Mat6::Zero();  // unweighted, for degeneracy
  double sq_sum = 0.0;
  std::size_t inliers = 0;

  void add(const Accum& o) {
    H += o.H;
    g += o.g;
    H_geo += o.H_geo;
    sq_sum += o.sq_sum;
    inliers += o.inliers;
  }
};

// One pass of correspondences at pose T: J = [((q - c) x n) / L, n], r = n . (q - m).
Accum accumulate(const ObjectModel& model, std::span<const Eigen::Vector3f> pts, const Eigen::Isometry3d& T,
                 const Eigen::Vector3d& c, double L, float gate, double tangential_gate, double robust_scale,
                 int threads, int stride = 1) {
  const double tangential_gate_sq = tangential_gate * tangential_gate;
  const auto R = T.rotation().cast<float>().eval();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const auto model_points = model.points();
  const int n = static_cast<int>(pts.size()) / stride;
  const double inv_scale_sq = 1.0 / (robust_scale * robust_scale);
  std::vector<Accum> partial(static_cast<std::size_t>(std::max(threads, 1)));
#pragma omp parallel num_threads(threads)
  {
#ifdef _OPENMP
    Accum& acc = partial[static_cast<std::size_t>(omp_get_thread_num())];
#else
    Accum& acc = partial[0];
#endif
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3f q = R * pts[static_cast<std::size_t>(i * stride)] + t;
      Neighbour nb;
      if (!model.nearest(q, gate, nb)) continue;
      const ModelPoint& mp = model_points[nb.id];
      if (mp.boundary || mp.normal.squaredNorm() < 0.5f) continue;
      // A model surface facing away from this sensor cannot be what it sees (the other side of a
      // thin part, e.g. an ear): such pairs would pull by the part's thickness.
      if (mp.normal.dot(t - q) <= 0.0f) continue;
      const Eigen::Vector3d qd = q.cast<double>();
      const Eigen::Vector3d nd = mp.normal.cast<double>();
      const Eigen::Vector3d diff = qd - mp.position_m.cast<double>();
      const double r = nd.dot(diff);
      // Across the surface a true pair is at most about the model's point spacing apart; farther
      // pairs are new surface next to the model, whose residual is not an alignment error.
      if ((diff - r * nd).squaredNorm() > tangential_gate_sq) continue;
      Vec6 J;
      J.head<3>() = (qd - c).cross(nd) / L;
      J.tail<3>() = nd;
      const double w = 1.0 / (1.0 + r * r * inv_scale_sq);
      const Mat6 JJ = J * J.transpose();
      acc.H.noalias() += w * JJ;
      acc.g.noalias() += (w * r) * J;
      acc.H_geo.noalias() += JJ;
      acc.sq_sum += r * r;
      acc.inliers += 1;
    }
  }
  Accum total;
  for (const Accum& a : partial) total.add(a);  // fixed order: same result for the same threads
  return total;
}

}  // namespace

IcpResult align_point_to_plane(const ObjectModel& model, std::span<const Eigen::Vector3f> points_sensor,
                               const Eigen::Isometry3d& T_init_world_sensor, const IcpSettings& s) {
  IcpResult result;
  result.T_world_sensor = T_init_world_sensor;
  result.source_points = points_sensor.size();
  if (points_sensor.empty() || model.empty()) return result;

  Eigen::Vector3d centroid_sensor = Eigen::Vector3d::Zero();
  for (const auto& p : points_sensor) centroid_sensor += p.cast<double>();
  centroid_sensor /= static_cast<double>(points_sensor.size());
  double rad_sq = 0.0;
  for (const auto& p : points_sensor) rad_sq += (p.cast<double>() - centroid_sensor).squaredNorm();
  const double L = std::max(std::sqrt(rad_sq / static_cast<double>(points_sensor.size())), 1e-3);

  const int threads = std::max(1, s.threads);
  Eigen::Isometry3d T = T_init_world_sensor;
  const double ratio = s.max_correspondence_final_m / s.max_correspondence_start_m;
  for (int k = 0; k < s.max_iterations; ++k) {
    const int ka = std::min(k, std::max(s.anneal_iterations, 1));
    const double gate = s.max_correspondence_start_m * std::pow(ratio, static_cast<double>(ka) / std::max(s.anneal_iterations, 1));
    const Eigen::Vector3d c = T * centroid_sensor;
    const Accum acc = accumulate(model, points_sensor, T, c, L, static_cast<float>(gate),
                                 std::max(gate * s.tangential_gate_fraction, s.tangential_gate_min_m), s.robust_scale_m,
                                 threads, k < s.anneal_iterations ? std::max(s.coarse_stride, 1) : 1);
    result.iterations = k + 1;
    if (acc.inliers < 6) break;
    Vec6 delta;
    if (s.constrain_below_ratio > 0.0) {
      // Solve in the eigenbasis and leave out the weak directions (a truncated pseudo-inverse).
      const Eigen::SelfAdjointEigenSolver<Mat6> es(acc.H);
      if (es.info() != Eigen::Success || !(es.eigenvalues()(5) > 0.0)) break;
      Vec6 y = es.eigenvectors().transpose() * acc.g;
      for (int i = 0; i < 6; ++i)
        y(i) = es.eigenvalues()(i) >= s.constrain_below_ratio * es.eigenvalues()(5) ? y(i) / es.eigenvalues()(i) : 0.0;
      delta = -(es.eigenvectors() * y);
    } else {
      Eigen::LDLT<Mat6> ldlt(acc.H);
      if (ldlt.info() != Eigen::Success) break;
      delta = -ldlt.solve(acc.g);
    }
    if (!delta.allFinite()) break;
    const Eigen::Vector3d omega = delta.head<3>() / L;
    const Eigen::Vector3d tau = delta.tail<3>();
    const double angle = omega.norm();
    Eigen::Matrix3d dR = Eigen::Matrix3d::Identity();
    if (angle > 0.0) dR = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.linear() = dR;
    step.translation() = c + tau - dR * c;
    T = step * T;
    if (k >= s.anneal_iterations && tau.norm() < s.converged_translation_m && angle < s.converged_rotation_rad) {
      result.converged = true;
      break;
    }
  }
  // Orthonormalise against drift from many small products.
  T.linear() = Eigen::Quaterniond(T.rotation()).normalized().toRotationMatrix();
  result.T_world_sensor = T;

  // Final figures at the final gate.
  const Eigen::Vector3d c = T * centroid_sensor;
  const Accum acc = accumulate(model, points_sensor, T, c, L, static_cast<float>(s.max_correspondence_final_m),
                               std::max(s.max_correspondence_final_m * s.tangential_gate_fraction, s.tangential_gate_min_m),
                               s.robust_scale_m, threads);
  result.inliers = acc.inliers;
  result.overlap = static_cast<double>(acc.inliers) / static_cast<double>(points_sensor.size());
  if (acc.inliers > 0) {
    result.rmse_m = std::sqrt(acc.sq_sum / static_cast<double>(acc.inliers));
    Eigen::SelfAdjointEigenSolver<Mat6> es(acc.H_geo / static_cast<double>(acc.inliers));
    result.eigenvalues = es.eigenvalues();
    result.weakest_direction = es.eigenvectors().col(0);
    const double largest = result.eigenvalues(5);
    result.degeneracy_ratio = largest > 0.0 ? std::max(result.eigenvalues(0), 0.0) / largest : 0.0;
    if (s.constrain_below_ratio > 0.0)
      for (int i = 0; i < 6; ++i) result.held_directions += result.eigenvalues(i) < s.constrain_below_ratio * largest;
  }
  return result;
}

}  // namespace vantage::registration
