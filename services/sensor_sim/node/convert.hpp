#pragma once
// The only place where the sensor node's IDL types meet its core types.

#include <cstdint>
#include <string>

#include <vantage/msg/arm.h>
#include <vantage/msg/sensor.h>

#include "vantage/core/error.hpp"
#include "vantage/kinematics/arm_model.hpp"

namespace vantage::sensor_sim::node {

struct ScanRequestData {
  std::string run_id;
  std::uint64_t scan_sequence = 0;
  std::uint64_t request_id = 0;
};

/// Beyond the generic header checks (done by the reader): a scan needs a sequence number >= 1
/// and a request id >= 1 (0 means unsolicited in RangeImage).
Expected<ScanRequestData> from_msg(const msg::ScanRequest& message);

/// Joint positions of a validated JointState; rejects values more than `tolerance_rad` outside
/// the arm's limits (a reading no real arm can give).
Expected<kinematics::Joints> joints_from_msg(const msg::JointState& message, const kinematics::ArmModel& arm,
                                             double tolerance_rad = 0.05);

}  // namespace vantage::sensor_sim::node
