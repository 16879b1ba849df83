#pragma once
// Surface normals of targets by PCA over kd-tree neighbours (paper Section III-C): for a far-side
// target (P_t2) from the model's points around it; for a near-edge target (P_t1) from the union of
// the model's points and the other targets around it, since the seen surface there is the
// occluding one. nanoflann stays inside the .cpp.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "vantage/core/error.hpp"
#include "vantage/nbv/targets.hpp"

namespace vantage::nbv {

/// A kd-tree over a point cloud (the model S, or targets).
class PointIndex {
 public:
  explicit PointIndex(std::vector<Eigen::Vector3f> points);
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  PointIndex& operator=(PointIndex&&) noexcept;

  std::size_t size() const;
  const std::vector<Eigen::Vector3f>& points() const;
  /// Indices of the points within `radius` of `q` (unordered).
  void radius(const Eigen::Vector3f& q, float radius_m, std::vector<std::uint32_t>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct NormalSettings {
  double radius_m = 0.025;   ///< neighbourhood radius for the PCA, m
  int min_neighbors = 6;     ///< fewer neighbours: fall back to the direction towards the scan's sensor
};

struct NormalStats {
  std::size_t pca = 0;        ///< normals from PCA
  std::size_t fallback = 0;   ///< normals from the fallback direction
};

/// Unit normal of the plane fitted to `points` (smallest-eigenvalue eigenvector of their
/// covariance); nullopt-like zero vector when fewer than 3 points.
Eigen::Vector3d pca_normal(std::span<const Eigen::Vector3f> points);

/// Sets every target's normal. Orientation (the sign PCA leaves open):
/// - far side (P_t2): towards the sensor that saw the surface, i.e. out of the surface into the
///   free side it was seen from;
/// - near edge (P_t1): the same side as the occluding surface's own outward normal (PCA of the
///   model around P_b1, oriented towards the sensor), i.e. away from the object's interior and
///   tilted towards the unseen side by the occlusion lines in the neighbourhood.
/// The sensor direction at a surface is stable (the return means incidence < breakdown angle),
/// while the plain "towards the sensor" test is unstable for P_t1, whose fitted plane contains
/// the nearly-grazing occlusion lines.
NormalStats estimate_normals(std::span<Target> targets, const PointIndex& model, const NormalSettings& settings);

}  // namespace vantage::nbv
