#include "convert.hpp"

#include <fmt/format.h>

#include "vantage/dds/convert.hpp"

namespace vantage::sensor_sim::node {

Expected<ScanRequestData> from_msg(const msg::ScanRequest& message) {
  auto header = dds::from_msg(message.header());
  if (!header) return std::unexpected(header.error());
  if (header->scan_sequence == 0) return fail(ErrorCode::kInvalidArgument, "ScanRequest: header.scan_sequence must be >= 1");
  if (message.request_id() == 0) return fail(ErrorCode::kInvalidArgument, "ScanRequest: request_id must be >= 1");
  return ScanRequestData{header->run_id, header->scan_sequence, message.request_id()};
}

Expected<kinematics::Joints> joints_from_msg(const msg::JointState& message, const kinematics::ArmModel& arm,
                                             double tolerance_rad) {
  auto state = dds::from_msg(message);
  if (!state) return std::unexpected(state.error());
  const auto& limits = arm.limits();
  for (int i = 0; i < 6; ++i) {
    const double q = state->positions_rad[i];
    if (q < limits.lower_rad[i] - tolerance_rad || q > limits.upper_rad[i] + tolerance_rad) {
      return fail(ErrorCode::kOutOfRange, fmt::format("JointState: joint {} = {:.4f} rad outside the limits [{:.4f}, {:.4f}]",
                                                      i + 1, q, limits.lower_rad[i], limits.upper_rad[i]));
    }
  }
  return state->positions_rad;
}

}  // namespace vantage::sensor_sim::node
