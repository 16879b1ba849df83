#pragma once
// Validation of every received message, field by field. Generated types enforce nothing
// (fastddsgen 2.3.0 accepts oversized sequences and any enum value), so Reader<T> runs
// validate() on each sample where it enters the process and drops, logs and counts the bad ones.
// The message of a failure names the field and the bad value.

#include <string_view>

#include <vantage/msg/arm.h>
#include <vantage/msg/common.h>
#include <vantage/msg/map.h>
#include <vantage/msg/model.h>
#include <vantage/msg/motion.h>
#include <vantage/msg/nbv.h>
#include <vantage/msg/sensor.h>
#include <vantage/msg/status.h>

#include "vantage/core/error.hpp"

namespace vantage::dds {

/// Limits of what a valid message may carry, beyond the IDL bounds.
inline constexpr double kQuaternionNormTolerance = 1e-6;   ///< | |q| - 1 | allowed
inline constexpr double kUnitVectorTolerance = 1e-3;       ///< | |n| - 1 | allowed for normals, axes
inline constexpr std::size_t kMaxMapPayloadBytes = 256u << 20;  ///< encoded map delta or snapshot
inline constexpr std::size_t kMaxModelUpdatePoints = 4u << 20;

// Enumerations: true for the values the IDL defines.
bool is_known(msg::AngularModel value);
bool is_known(msg::MotionOutcome value);
bool is_known(msg::MapEncoding value);
bool is_known(msg::RegistrationStatus value);
bool is_known(msg::ViewPlanMethod value);
bool is_known(msg::ViewPlanStatus value);
bool is_known(msg::PlanMode value);
bool is_known(msg::PlanStatus value);
bool is_known(msg::GoalFailure value);
bool is_known(msg::ServiceState value);

std::string_view to_string(msg::PlanStatus value);
std::string_view to_string(msg::ViewPlanStatus value);
std::string_view to_string(msg::RegistrationStatus value);
std::string_view to_string(msg::MotionOutcome value);
std::string_view to_string(msg::ServiceState value);

// Parts.
Expected<void> validate(const msg::Header& header);
Expected<void> validate(const msg::Pose& pose);
Expected<void> validate(const msg::TrajectoryPoint& point);
Expected<void> validate(const msg::GridSpec& grid);

// Top-level messages (one per topic type).
Expected<void> validate(const msg::JointState& message);
Expected<void> validate(const msg::JointTrajectory& message);
Expected<void> validate(const msg::MotionResult& message);
Expected<void> validate(const msg::ScanRequest& message);
Expected<void> validate(const msg::RangeImage& message);
Expected<void> validate(const msg::MapDelta& message);
Expected<void> validate(const msg::MapSnapshot& message);
Expected<void> validate(const msg::RegisteredScan& message);
Expected<void> validate(const msg::ModelUpdate& message);
Expected<void> validate(const msg::ViewPlanRequest& message);
Expected<void> validate(const msg::ViewCandidates& message);
Expected<void> validate(const msg::PlanRequest& message);
Expected<void> validate(const msg::PlanResult& message);
Expected<void> validate(const msg::ServiceStatus& message);

}  // namespace vantage::dds
