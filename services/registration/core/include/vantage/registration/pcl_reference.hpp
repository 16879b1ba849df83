#pragma once
// PCL's aligners on the same inputs as ours, for the benchmark and the tests (the reference the
// issue names). Eigen-only interface: PCL stays inside this library's sources.

#include <cstdint>
#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vantage/registration/object_model.hpp"

namespace vantage::registration {

enum class ReferenceMethod : std::uint8_t {
  kPointToPoint = 0,  ///< pcl::IterativeClosestPoint
  kGicp = 1,          ///< pcl::GeneralizedIterativeClosestPoint
};

struct ReferenceSettings {
  double max_correspondence_m = 0.03;     ///< PCL's correspondence distance
  int max_iterations = 50;
  double transformation_epsilon = 1e-10;  ///< PCL's convergence on the squared step
  double fitness_epsilon = 1e-10;         ///< PCL's convergence on the mean squared error change
};

struct ReferenceResult {
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
  bool converged = false;
  double fitness_m2 = 0.0;   ///< PCL's getFitnessScore (mean squared distance)
  double seconds = 0.0;      ///< target set-up (kd-tree) + alignment
};

/// Aligns `source_sensor` (sensor frame) to the model points (world), from `T_init_world_sensor`.
ReferenceResult pcl_align(ReferenceMethod method, std::span<const Eigen::Vector3f> source_sensor,
                          std::span<const ModelPoint> target_world, const Eigen::Isometry3d& T_init_world_sensor,
                          const ReferenceSettings& settings);

}  // namespace vantage::registration
