#pragma once
#include <filesystem>
#include <random>

#include "vantage/kinematics/arm_model.hpp"

namespace vantage::kinematics::test {

inline std::filesystem::path kr5_urdf() {
  return std::filesystem::path(VANTAGE_SOURCE_DIR) / "config/robots/kuka_kr5_sixx_r650/kr5_sixx_r650.urdf";
}

/// A z-up base pose away from the origin, so that world and base frames differ.
inline geometry::Pose test_base() {
  return geometry::from_xyz_rpy(Eigen::Vector3d(0.3, -0.2, 0.1), Eigen::Vector3d(0.0, 0.0, 0.4));
}

inline Joints random_joints(const JointLimits& l, std::mt19937_64& rng) {
  Joints q;
  for (int i = 0; i < 6; ++i) q[i] = std::uniform_real_distribution<double>(l.lower_rad[i], l.upper_rad[i])(rng);
  return q;
}

}  // namespace vantage::kinematics::test
