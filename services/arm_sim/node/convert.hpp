#pragma once
// The only place where the arm node's IDL types meet its core types.

#include <cstdint>
#include <string>

#include <vantage/msg/arm.h>

#include "vantage/arm_sim/arm_simulator.hpp"
#include "vantage/core/error.hpp"

namespace vantage::arm_sim::node {

struct TrajectoryRequest {
  std::string run_id;
  std::uint64_t request_id = 0;
  std::uint64_t plan_request_id = 0;
  Trajectory trajectory;
};

/// Beyond the reader's generic checks: the point count bound, finite positions, velocities and
/// times, non-negative times. Limits, velocities and timing against the arm are the core's checks.
Expected<TrajectoryRequest> from_msg(const msg::JointTrajectory& message);

/// The MotionResult for a report; `measured_rad` are the encoder readings at the end. The reason
/// is cut to the IDL bound explicitly (the generated string would cut it silently).
msg::MotionResult to_msg(const msg::Header& header, std::uint64_t request_id, const MotionReport& report,
                         const Joints& measured_rad);

/// Cuts `text` to at most `max_chars` bytes, marking the cut with "...".
std::string bounded(std::string text, std::size_t max_chars);

}  // namespace vantage::arm_sim::node
