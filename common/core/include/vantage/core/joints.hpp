#pragma once
// The arm's joint vector, one type for every core and node: kinematics, motion, mapping,
// registration, the coordinator, the sensor's measured state, the scene's start and the range
// image's joints at scan time. Messages keep the IDL's double[6]; each node converts once
// (dds::to_joints / dds::to_array).

#include <Eigen/Core>

namespace vantage {

inline constexpr int kNumJoints = 6;
using Joints = Eigen::Matrix<double, kNumJoints, 1>;  ///< rad (or rad/s for a velocity), joint 1 first

}  // namespace vantage
