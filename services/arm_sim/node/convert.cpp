#include "convert.hpp"

#include <fmt/format.h>

#include <cmath>

#include "vantage/dds/convert.hpp"

namespace vantage::arm_sim::node {

Expected<TrajectoryRequest> from_msg(const msg::JointTrajectory& m) {
  TrajectoryRequest r;
  auto header = dds::from_msg(m.header());
  if (!header) return std::unexpected(header.error());
  r.run_id = header->run_id;
  r.request_id = m.request_id();
  r.plan_request_id = m.plan_request_id();
  if (r.request_id == 0) return fail(ErrorCode::kInvalidArgument, "JointTrajectory: request_id must be >= 1");
  if (m.points().empty()) return fail(ErrorCode::kInvalidArgument, "JointTrajectory: no points");
  if (m.points().size() > msg::kMaxTrajectoryPoints) {
    return fail(ErrorCode::kInvalidArgument,
                fmt::format("JointTrajectory: {} points exceed the bound {}", m.points().size(), msg::kMaxTrajectoryPoints));
  }
  r.trajectory.points.reserve(m.points().size());
  for (std::size_t k = 0; k < m.points().size(); ++k) {
    const auto& p = m.points()[k];
    TrajectoryPoint tp;
    tp.positions_rad = dds::to_joints(p.positions_rad());
    tp.velocities_rad_s = dds::to_joints(p.velocities_rad_s());
    tp.time_from_start_s = p.time_from_start_s();
    if (!tp.positions_rad.allFinite() || !tp.velocities_rad_s.allFinite() || !std::isfinite(tp.time_from_start_s) ||
        tp.time_from_start_s < 0.0) {
      return fail(ErrorCode::kInvalidArgument, fmt::format("JointTrajectory: point {} has a non-finite or negative value", k));
    }
    r.trajectory.points.push_back(tp);
  }
  return r;
}

std::string bounded(std::string text, std::size_t max_chars) {
  if (text.size() <= max_chars) return text;
  text.resize(max_chars - 3);
  return text + "...";
}

msg::MotionResult to_msg(const msg::Header& header, std::uint64_t request_id, const MotionReport& report,
                         const Joints& measured_rad) {
  msg::MotionResult m;
  m.header(header);
  m.request_id(request_id);
  switch (report.outcome) {
    case MotionOutcome::kReached: m.outcome(msg::kMotionReached); break;
    case MotionOutcome::kCollision: m.outcome(msg::kMotionCollision); break;
    case MotionOutcome::kRejected: m.outcome(msg::kMotionRejected); break;
  }
  m.reason(bounded(report.reason, 255));
  m.final_positions_rad(dds::to_array(measured_rad));
  m.duration_s(std::max(0.0, report.duration_s));
  return m;
}

}  // namespace vantage::arm_sim::node
