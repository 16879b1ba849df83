#pragma once
// Conversions between the generated message types and the project's plain types, for the
// message parts every node shares (header, pose, joint state, range image). Each conversion from
// a message validates what it converts and says what is wrong; service-specific conversions live
// in each node's convert.{hpp,cpp}.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include <vantage/msg/arm.h>
#include <vantage/msg/common.h>
#include <vantage/msg/motion.h>
#include <vantage/msg/nbv.h>
#include <vantage/msg/sensor.h>

#include "vantage/core/error.hpp"
#include "vantage/core/explore_weights.hpp"
#include "vantage/core/joints.hpp"
#include "vantage/core/plan_status.hpp"
#include "vantage/core/view_method.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::dds {

/// Nanoseconds since the Unix epoch (system clock).
std::uint64_t now_ns();

/// A header. Throws std::length_error when run_id or frame_id exceed msg::kMaxIdLength (the
/// generated bounded strings would cut them silently).
msg::Header make_header(std::string_view run_id, std::uint64_t scan_sequence, std::string_view frame_id,
                        std::uint64_t stamp_ns = now_ns());

struct HeaderData {
  std::string run_id;
  std::uint64_t scan_sequence = 0;
  std::uint64_t stamp_ns = 0;
  std::string frame_id;
};
Expected<HeaderData> from_msg(const msg::Header& header);

/// Rejects non-finite values and a quaternion whose norm is off 1 by more than
/// kQuaternionNormTolerance; the result's rotation is exactly orthonormal.
Expected<geometry::Pose> to_pose(const msg::Pose& pose);
msg::Pose to_msg(const geometry::Pose& pose);
/// As they are (validate() checks finiteness).
Eigen::Vector3d to_eigen(const msg::Vector3& v);
msg::Vector3 to_msg(const Eigen::Vector3d& v);

/// The one joint vector from a message's double[6] and back (RangeImage, JointState, the scene's start).
Joints to_joints(const std::array<double, kNumJoints>& values);
std::array<double, kNumJoints> to_array(const Joints& joints);

struct JointStateData {
  HeaderData header;
  Joints positions_rad = Joints::Zero();
  Joints velocities_rad_s = Joints::Zero();
};
Expected<JointStateData> from_msg(const msg::JointState& message);
msg::JointState to_msg(const msg::Header& header, const Joints& positions_rad, const Joints& velocities_rad_s);

/// A received range image as the sensor model's type: validated (sizes, enum, fov, ranges, pose,
/// joints, values). The spec fields the message does not carry (breakdown angle, noise) keep
/// their SensorSpec defaults; a consumer that needs them reads the sensor's configuration.
Expected<sensor_model::RangeImage> to_range_image(const msg::RangeImage& message);
/// The message for `image`; fails when the image itself is invalid or larger than the IDL bound.
Expected<msg::RangeImage> to_msg(const sensor_model::RangeImage& image, std::string_view run_id,
                                 std::string_view frame_id = "sensor", std::uint64_t request_id = 0);

/// A plan's outcome to the PlanResult message and back: one value for one value, so nothing is
/// lost on the way (a status this build does not know comes back kFailed).
msg::PlanStatus to_msg(PlanStatus status);
PlanStatus from_msg(msg::PlanStatus status);

/// What an exploration request should resolve, as the PlanRequest's mode and back: kViewsAndRoadmap
/// is kPlanExplore, kViewsOnly kPlanExploreForViews; the other modes (to views, sweep) are no
/// exploration and give nullopt.
msg::PlanMode to_msg(ExploreWeights weights);
std::optional<ExploreWeights> explore_weights_of(msg::PlanMode mode);

/// The view planner as the ViewPlanRequest's method and back, one value for one value;
/// kMethodBruteForce is a message value no node serves (a reference for benchmarks).
msg::ViewPlanMethod to_msg(ViewMethod method);
Expected<ViewMethod> from_msg(msg::ViewPlanMethod method);

}  // namespace vantage::dds
