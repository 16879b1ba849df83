#pragma once
// Point-to-plane ICP of a scan against the object model (Gauss-Newton on the model's local
// planes, kd-tree correspondences, both cores), with the figures the acceptance checks need:
// inlier RMSE, overlap, and the eigenvalues of the point-to-plane Hessian (degeneracy).

#include <cstddef>
#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vantage/registration/object_model.hpp"

namespace vantage::registration {

struct IcpSettings {
  int max_iterations = 40;                   ///< Gauss-Newton iterations at most
  double max_correspondence_start_m = 0.03;  ///< correspondence gate in the first iteration
  double max_correspondence_final_m = 0.005; ///< gate after annealing; also the overlap radius
  int anneal_iterations = 8;
  /// Pairs farther apart across the model surface than max(gate * fraction, min) are dropped.
  double tangential_gate_fraction = 0.5;
  double tangential_gate_min_m = 0.004;                 ///< iterations over which the gate shrinks (geometric)
  int coarse_stride = 4;                     ///< while the gate anneals, use every n-th point only
  double robust_scale_m = 0.002;             ///< Cauchy scale on the point-to-plane residual
  double converged_translation_m = 1e-5;     ///< stop when a step moves less than this ...
  double converged_rotation_rad = 1e-6;      ///< ... and rotates less than this
  int threads = 2;                           ///< OpenMP threads for correspondence search
  /// Degeneracy-aware steps (Zhang, Kaess and Singh, ICRA 2016): directions whose Hessian
  /// eigenvalue is below this fraction of the largest get no update, so they keep the initial
  /// (arm-reported) pose instead of sliding along a plane on noise. 0: plain Gauss-Newton.
  double constrain_below_ratio = 0.0;
};

struct IcpResult {
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();  ///< refined pose
  int iterations = 0;
  bool converged = false;           ///< step below the thresholds before max_iterations
  std::size_t source_points = 0;    ///< scan points used
  std::size_t inliers = 0;          ///< with a model point within max_correspondence_final_m
  double overlap = 0.0;             ///< inliers / source_points
  double rmse_m = 0.0;              ///< RMS point-to-plane residual of the inliers
  /// Eigenvalues (ascending) of the inlier Hessian per point, rotations scaled by the points'
  /// RMS radius about their centroid so that all six are dimensionless and comparable.
  Eigen::Matrix<double, 6, 1> eigenvalues = Eigen::Matrix<double, 6, 1>::Zero();
  /// Direction of the weakest constraint (eigenvector of the smallest eigenvalue; [rot; trans]).
  Eigen::Matrix<double, 6, 1> weakest_direction = Eigen::Matrix<double, 6, 1>::Zero();
  double degeneracy_ratio = 0.0;    ///< smallest / largest eigenvalue (0: unconstrained direction)
  /// Directions held at the initial pose (constrain_below_ratio), in the final Hessian.
  int held_directions = 0;
};

/// Aligns `points_sensor` (sensor frame) to `model`, starting from `T_init_world_sensor`.
IcpResult align_point_to_plane(const ObjectModel& model, std::span<const Eigen::Vector3f> points_sensor,
                               const Eigen::Isometry3d& T_init_world_sensor, const IcpSettings& settings);

}  // namespace vantage::registration
