#pragma once
// Internal state of ArmModel, shared by the kinematics translation units.

#include <array>
#include <string>
#include <vector>

#include "vantage/kinematics/arm_model.hpp"

namespace vantage::kinematics {

struct ArmModel::Impl {
  std::string name;
  JointLimits limits;
  std::array<std::string, 6> joint_names;
  std::vector<std::string> frame_names;          // kNumFrames
  std::array<geometry::Pose, 6> T_parent_joint;  // joint frame in the parent link frame
  std::array<Eigen::Vector3d, 6> axis;           // unit axis in the joint frame
  std::array<LinkShape, kNumFrames> shapes;      // [7] = sensor body
  geometry::Pose T_world_base = geometry::Pose::Identity();
  SensorMount mount;
  OrthoParallelParams params;
  DerivationReport derivation;
  Joints home = Joints::Zero();

  // Precomputed for fast FK: fixed rotation (identity flagged), translation, and the axis as a
  // signed coordinate axis when it is one (0/1/2 = x/y/z, -1 = general).
  std::array<Eigen::Matrix3d, 6> fixed_R;
  std::array<Eigen::Vector3d, 6> fixed_t;
  std::array<bool, 6> fixed_identity{};
  std::array<int, 6> axis_index{};
  std::array<double, 6> axis_sign{};
  void prepare();
  /// Applies joint j at angle q to (R, p): (R, p) <- (R, p) * T_parent_joint[j] * Rot(axis_j, q).
  void step(int j, double q, Eigen::Matrix3d& R, Eigen::Vector3d& p) const;

  /// T_base_flange through the URDF chain.
  geometry::Pose chain(const Joints& q) const;
  void update_sensor_shape();
};

namespace detail {
/// Derives the ortho-parallel parameters from the chain at q = 0; throws ConfigError (prefixed by
/// `source`) when the geometry is not ortho-parallel with a spherical wrist.
OrthoParallelParams derive_params(const ArmModel::Impl& arm, const std::string& source);
/// Largest FK difference between the chain and the parameter model over `samples` random q.
DerivationReport verify_params(const ArmModel::Impl& arm, const OrthoParallelParams& p, int samples);
/// The built-in URDF text by name, or empty.
std::string_view builtin_urdf(std::string_view name);
}  // namespace detail

}  // namespace vantage::kinematics
