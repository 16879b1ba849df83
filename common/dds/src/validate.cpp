#include "vantage/dds/validate.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <fmt/format.h>

namespace vantage::dds {
namespace {

std::unexpected<Error> invalid(std::string message) {
  return fail(ErrorCode::kInvalidArgument, std::move(message));
}

// Prefixes a nested failure with the field it came from ("goals[3].T_world_sensor: ...").
Expected<void> in(std::string_view field, Expected<void> result) {
  if (result) return result;
  return invalid(fmt::format("{}: {}", field, result.error().message));
}

template <typename Array>
Expected<void> all_finite(std::string_view field, const Array& values) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) return invalid(fmt::format("{}[{}] = {} is not finite", field, i, values[i]));
  }
  return {};
}

Expected<void> finite_non_negative(std::string_view field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) return invalid(fmt::format("{} = {} must be finite and >= 0", field, value));
  return {};
}

Expected<void> fraction(std::string_view field, double value) {
  if (!(value >= 0.0 && value <= 1.0)) return invalid(fmt::format("{} = {} outside [0, 1]", field, value));
  return {};
}

template <typename Enum>
Expected<void> known(std::string_view field, Enum value) {
  if (!is_known(value)) return invalid(fmt::format("{} = {} is not a known value", field, static_cast<std::uint32_t>(value)));
  return {};
}

template <typename Seq>
Expected<void> max_size(std::string_view field, const Seq& seq, std::size_t bound) {
  if (seq.size() > bound) return invalid(fmt::format("{} has {} elements, more than the bound {}", field, seq.size(), bound));
  return {};
}

// Bounded strings arrive as fixed_string: length is capped, content is not.
template <typename Str>
Expected<void> printable(std::string_view field, const Str& text) {
  const std::string s = text.to_string();
  for (unsigned char c : s) {
    if (c < 0x20 || c == 0x7f) return invalid(fmt::format("{} contains a control character (0x{:02x})", field, c));
  }
  return {};
}

Expected<void> vector3(std::string_view field, const msg::Vector3& v) {
  if (!(std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()))) {
    return invalid(fmt::format("{} = ({}, {}, {}) is not finite", field, v.x(), v.y(), v.z()));
  }
  return {};
}

Expected<void> unit_vector(std::string_view field, const msg::Vector3& v) {
  if (auto ok = vector3(field, v); !ok) return ok;
  const double norm = std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z());
  if (std::abs(norm - 1.0) > kUnitVectorTolerance) return invalid(fmt::format("{} has norm {}, not 1", field, norm));
  return {};
}

Expected<void> trajectory(std::string_view field, const std::vector<msg::TrajectoryPoint>& points) {
  if (auto ok = max_size(field, points, msg::kMaxTrajectoryPoints); !ok) return ok;
  double previous = -1.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (auto ok = in(fmt::format("{}[{}]", field, i), validate(points[i])); !ok) return ok;
    const double t = points[i].time_from_start_s();
    if (!(t > previous)) {
      return invalid(fmt::format("{}[{}].time_from_start_s = {} does not increase (previous {})", field, i, t, previous));
    }
    previous = t;
  }
  return {};
}

}  // namespace

bool is_known(msg::AngularModel value) { return value == msg::kEquidistantCone; }

bool is_known(msg::MotionOutcome value) {
  switch (value) {
    case msg::kMotionReached:
    case msg::kMotionCollision:
    case msg::kMotionRejected:
      return true;
  }
  return false;
}

bool is_known(msg::MapEncoding value) { return value == msg::kMapEncodingVmd1; }

bool is_known(msg::RegistrationStatus value) {
  switch (value) {
    case msg::kRegistrationOk:
    case msg::kRegistrationFirstScan:
    case msg::kRegistrationNotConverged:
    case msg::kRegistrationLowOverlap:
    case msg::kRegistrationBadInput:
    case msg::kRegistrationFailed:
      return true;
  }
  return false;
}

bool is_known(msg::ViewPlanMethod value) {
  switch (value) {
    case msg::kMethodPaper:
    case msg::kMethodBruteForce:
    case msg::kMethodUnknownVolume:
    case msg::kMethodRandom:
      return true;
  }
  return false;
}

bool is_known(msg::ViewPlanStatus value) { return !to_string(value).empty(); }
bool is_known(msg::PlanStatus value) { return !to_string(value).empty(); }

bool is_known(msg::PlanMode value) {
  return value == msg::kPlanToViews || value == msg::kPlanExplore || value == msg::kPlanExploreForViews || value == msg::kPlanSweep;
}

bool is_known(msg::GoalFailure value) {
  switch (value) {
    case msg::kGoalChosen:
    case msg::kGoalNoIk:
    case msg::kGoalInCollision:
    case msg::kGoalInUnknown:
    case msg::kGoalUnreachable:
    case msg::kGoalNotTried:
      return true;
  }
  return false;
}

bool is_known(msg::ServiceState value) { return !to_string(value).empty(); }

std::string_view to_string(msg::PlanStatus value) {
  switch (value) {
    case msg::kPlanOk: return "ok";
    case msg::kPlanNoIk: return "no_ik";
    case msg::kPlanAllGoalsInCollision: return "all_goals_in_collision";
    case msg::kPlanUnreachable: return "unreachable";
    case msg::kPlanTimeout: return "timeout";
    case msg::kPlanBadRequest: return "bad_request";
    case msg::kPlanVersionUnavailable: return "version_unavailable";
    case msg::kPlanStartInCollision: return "start_in_collision";
    case msg::kPlanFailed: return "failed";
    case msg::kPlanNothingToExplore: return "nothing_to_explore";
    case msg::kPlanGoalsUnknown: return "goals_unknown";
  }
  return {};
}

std::string_view to_string(msg::ViewPlanStatus value) {
  switch (value) {
    case msg::kViewPlanOk: return "ok";
    case msg::kViewPlanNoTargets: return "no_targets";
    case msg::kViewPlanNoCandidates: return "no_candidates";
    case msg::kViewPlanVersionUnavailable: return "version_unavailable";
    case msg::kViewPlanTimeout: return "timeout";
    case msg::kViewPlanBadRequest: return "bad_request";
    case msg::kViewPlanFailed: return "failed";
  }
  return {};
}

std::string_view to_string(msg::RegistrationStatus value) {
  switch (value) {
    case msg::kRegistrationOk: return "ok";
    case msg::kRegistrationFirstScan: return "first_scan";
    case msg::kRegistrationNotConverged: return "not_converged";
    case msg::kRegistrationLowOverlap: return "low_overlap";
    case msg::kRegistrationBadInput: return "bad_input";
    case msg::kRegistrationFailed: return "failed";
  }
  return {};
}

std::string_view to_string(msg::MotionOutcome value) {
  switch (value) {
    case msg::kMotionReached: return "reached";
    case msg::kMotionCollision: return "collision";
    case msg::kMotionRejected: return "rejected";
  }
  return {};
}

std::string_view to_string(msg::ServiceState value) {
  switch (value) {
    case msg::kStateStarting: return "starting";
    case msg::kStateReady: return "ready";
    case msg::kStateBusy: return "busy";
    case msg::kStateDegraded: return "degraded";
    case msg::kStateStopping: return "stopping";
    case msg::kStateFailed: return "failed";
  }
  return {};
}

Expected<void> validate(const msg::Header& header) {
  if (auto ok = printable("header.run_id", header.run_id()); !ok) return ok;
  return printable("header.frame_id", header.frame_id());
}

Expected<void> validate(const msg::Pose& pose) {
  if (auto ok = vector3("position", pose.position()); !ok) return ok;
  const auto& q = pose.orientation();
  if (!(std::isfinite(q.x()) && std::isfinite(q.y()) && std::isfinite(q.z()) && std::isfinite(q.w()))) {
    return invalid(fmt::format("orientation ({}, {}, {}, {}) is not finite", q.x(), q.y(), q.z(), q.w()));
  }
  const double norm = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
  if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    return invalid(fmt::format("orientation has norm {}, not a unit quaternion", norm));
  }
  return {};
}

Expected<void> validate(const msg::TrajectoryPoint& point) {
  if (auto ok = all_finite("positions_rad", point.positions_rad()); !ok) return ok;
  if (auto ok = all_finite("velocities_rad_s", point.velocities_rad_s()); !ok) return ok;
  return finite_non_negative("time_from_start_s", point.time_from_start_s());
}

Expected<void> validate(const msg::GridSpec& grid) {
  if (auto ok = vector3("origin_m", grid.origin_m()); !ok) return ok;
  if (!(std::isfinite(grid.voxel_m()) && grid.voxel_m() > 0.0)) return invalid(fmt::format("voxel_m = {} must be > 0", grid.voxel_m()));
  double voxels = 1.0;
  for (std::size_t i = 0; i < 3; ++i) {
    if (grid.dims()[i] == 0 || grid.dims()[i] > (1u << 16)) {
      return invalid(fmt::format("dims[{}] = {} outside 1..65536", i, grid.dims()[i]));
    }
    voxels *= grid.dims()[i];
  }
  if (voxels >= 4294967295.0) return invalid(fmt::format("{} voxels: too many for 32-bit indices", voxels));
  return {};
}

Expected<void> validate(const msg::JointState& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (auto ok = all_finite("positions_rad", m.positions_rad()); !ok) return ok;
  return all_finite("velocities_rad_s", m.velocities_rad_s());
}

Expected<void> validate(const msg::JointTrajectory& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (m.points().empty()) return invalid("points is empty");
  return trajectory("points", m.points());
}

Expected<void> validate(const msg::MotionResult& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (auto ok = known("outcome", m.outcome()); !ok) return ok;
  if (auto ok = printable("reason", m.reason()); !ok) return ok;
  if (auto ok = all_finite("final_positions_rad", m.final_positions_rad()); !ok) return ok;
  return finite_non_negative("duration_s", m.duration_s());
}

Expected<void> validate(const msg::ScanRequest& m) { return validate(m.header()); }

Expected<void> validate(const msg::RangeImage& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (auto ok = known("angular_model", m.angular_model()); !ok) return ok;
  if (m.width() == 0 || m.height() == 0) return invalid(fmt::format("image size {}x{} is empty", m.width(), m.height()));
  const std::uint64_t pixels = std::uint64_t{m.width()} * m.height();
  if (pixels > msg::kMaxRangePixels) {
    return invalid(fmt::format("image size {}x{} exceeds {} pixels", m.width(), m.height(), msg::kMaxRangePixels));
  }
  if (m.ranges_m().size() != pixels) {
    return invalid(fmt::format("ranges_m has {} values, expected width x height = {}x{} = {}", m.ranges_m().size(),
                               m.width(), m.height(), pixels));
  }
  if (!(m.fov_rad() > 0.0 && m.fov_rad() < std::numbers::pi)) return invalid(fmt::format("fov_rad = {} outside (0, pi)", m.fov_rad()));
  if (!(m.min_range_m() >= 0.0 && m.max_range_m() > m.min_range_m() && std::isfinite(m.max_range_m()))) {
    return invalid(fmt::format("min_range_m = {}, max_range_m = {}: need 0 <= min < max < inf", m.min_range_m(), m.max_range_m()));
  }
  if (auto ok = in("T_world_sensor", validate(m.T_world_sensor())); !ok) return ok;
  if (auto ok = all_finite("joints_rad", m.joints_rad()); !ok) return ok;
  // REP 117: NaN, +Inf and -Inf are legal; a finite range must be a distance.
  // Counted without branches first (vectorises: this runs on every image at every hop), then
  // located only when there is one.
  const auto& r = m.ranges_m();
  constexpr float kMinusInf = -std::numeric_limits<float>::infinity();
  std::size_t negatives = 0;
  for (const float v : r) negatives += static_cast<std::size_t>((v < 0.0f) & (v > kMinusInf));
  if (negatives > 0) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (r[i] < 0.0f && r[i] > kMinusInf) {
        return invalid(fmt::format("ranges_m[{}] = {} is negative ({} negative values)", i, r[i], negatives));
      }
    }
  }
  return {};
}

Expected<void> validate(const msg::MapDelta& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (!(m.new_version() > m.base_version())) {
    return invalid(fmt::format("new_version {} is not after base_version {}", m.new_version(), m.base_version()));
  }
  if (auto ok = in("grid", validate(m.grid())); !ok) return ok;
  if (auto ok = known("encoding", m.encoding()); !ok) return ok;
  if (m.payload().empty()) return invalid("payload is empty");
  return max_size("payload", m.payload(), kMaxMapPayloadBytes);
}

Expected<void> validate(const msg::MapSnapshot& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (auto ok = in("grid", validate(m.grid())); !ok) return ok;
  if (auto ok = known("encoding", m.encoding()); !ok) return ok;
  if (m.payload().empty()) return invalid("payload is empty");
  return max_size("payload", m.payload(), kMaxMapPayloadBytes);
}

Expected<void> validate(const msg::RegisteredScan& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (auto ok = known("status", m.status()); !ok) return ok;
  if (auto ok = printable("reason", m.reason()); !ok) return ok;
  if (auto ok = in("T_world_sensor", validate(m.T_world_sensor())); !ok) return ok;
  if (auto ok = finite_non_negative("fitness_rmse_m", m.fitness_rmse_m()); !ok) return ok;
  return fraction("inlier_fraction", m.inlier_fraction());
}

Expected<void> validate(const msg::ModelUpdate& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (!(m.model_version() > m.base_model_version())) {
    return invalid(fmt::format("model_version {} is not after base_model_version {}", m.model_version(), m.base_model_version()));
  }
  if (auto ok = max_size("points", m.points(), kMaxModelUpdatePoints); !ok) return ok;
  for (std::size_t i = 0; i < m.points().size(); ++i) {
    const auto& p = m.points()[i];
    if (auto ok = all_finite(fmt::format("points[{}].position_m", i), p.position_m()); !ok) return ok;
    if (auto ok = all_finite(fmt::format("points[{}].normal", i), p.normal()); !ok) return ok;
    const auto& n = p.normal();
    const double norm = std::sqrt(double{n[0]} * n[0] + double{n[1]} * n[1] + double{n[2]} * n[2]);
    if (norm != 0.0 && std::abs(norm - 1.0) > kUnitVectorTolerance) {
      return invalid(fmt::format("points[{}].normal has norm {}: neither unit nor zero", i, norm));
    }
  }
  return {};
}

Expected<void> validate(const msg::ViewPlanRequest& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (auto ok = known("method", m.method()); !ok) return ok;
  if (m.top_k() < 1 || m.top_k() > msg::kMaxViewCandidates) {
    return invalid(fmt::format("top_k = {} outside 1..{}", m.top_k(), msg::kMaxViewCandidates));
  }
  if (auto ok = max_size("targets", m.targets(), msg::kMaxViewTargets); !ok) return ok;
  // The targets' values are the nbv service's to check: it answers bad ones with
  // kViewPlanBadRequest and the reason, which a drop here would turn into a silent timeout.
  if (!(std::isfinite(m.time_budget_s()) && m.time_budget_s() > 0.0)) {
    return invalid(fmt::format("time_budget_s = {} must be > 0", m.time_budget_s()));
  }
  return {};
}

Expected<void> validate(const msg::ViewCandidates& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (auto ok = known("status", m.status()); !ok) return ok;
  if (auto ok = printable("reason", m.reason()); !ok) return ok;
  if (auto ok = max_size("candidates", m.candidates(), msg::kMaxViewCandidates); !ok) return ok;
  if (m.status() == msg::kViewPlanOk && m.candidates().empty()) return invalid("status ok with no candidates");
  for (std::size_t i = 0; i < m.candidates().size(); ++i) {
    const auto& c = m.candidates()[i];
    const std::string field = fmt::format("candidates[{}]", i);
    if (auto ok = in(field + ".T_world_sensor", validate(c.T_world_sensor())); !ok) return ok;
    if (auto ok = unit_vector(field + ".viewing_axis", c.viewing_axis()); !ok) return ok;
    if (!std::isfinite(c.score())) return invalid(fmt::format("{}.score = {} is not finite", field, c.score()));
    if (auto ok = fraction(field + ".overlap_fraction", c.overlap_fraction()); !ok) return ok;
  }
  return finite_non_negative("planning_time_s", m.planning_time_s());
}

Expected<void> validate(const msg::PlanRequest& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (auto ok = all_finite("start_rad", m.start_rad()); !ok) return ok;
  if (auto ok = known("mode", m.mode()); !ok) return ok;
  if (auto ok = max_size("goals", m.goals(), msg::kMaxPlanGoals); !ok) return ok;
  if (m.mode() == msg::kPlanToViews && m.goals().empty()) return invalid("mode to_views with no goals");
  if (m.mode() == msg::kPlanExploreForViews && m.goals().empty()) return invalid("mode explore_for_views with no goals");
  if (m.mode() == msg::kPlanSweep && !m.goals().empty()) return invalid("mode sweep with goals");
  for (std::size_t i = 0; i < m.goals().size(); ++i) {
    if (auto ok = in(fmt::format("goals[{}].T_world_sensor", i), validate(m.goals()[i].T_world_sensor())); !ok) return ok;
  }
  if (!(std::isfinite(m.time_budget_s()) && m.time_budget_s() > 0.0)) {
    return invalid(fmt::format("time_budget_s = {} must be > 0", m.time_budget_s()));
  }
  return {};
}

Expected<void> validate(const msg::PlanResult& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  if (auto ok = known("status", m.status()); !ok) return ok;
  if (auto ok = printable("reason", m.reason()); !ok) return ok;
  if (m.chosen_goal_index() < -1) return invalid(fmt::format("chosen_goal_index = {} < -1", m.chosen_goal_index()));
  if (auto ok = max_size("goal_results", m.goal_results(), msg::kMaxPlanGoals); !ok) return ok;
  if (m.chosen_goal_index() >= 0 && static_cast<std::size_t>(m.chosen_goal_index()) >= m.goal_results().size()) {
    return invalid(fmt::format("chosen_goal_index = {} but only {} goal results", m.chosen_goal_index(), m.goal_results().size()));
  }
  for (std::size_t i = 0; i < m.goal_results().size(); ++i) {
    if (auto ok = known(fmt::format("goal_results[{}].failure", i), m.goal_results()[i].failure()); !ok) return ok;
    if (auto ok = printable(fmt::format("goal_results[{}].reason", i), m.goal_results()[i].reason()); !ok) return ok;
  }
  if (m.status() == msg::kPlanOk) {
    if (m.trajectory().empty()) return invalid("status ok with an empty trajectory");
    if (auto ok = in("goal_T_world_sensor", validate(m.goal_T_world_sensor())); !ok) return ok;
  }
  if (auto ok = trajectory("trajectory", m.trajectory()); !ok) return ok;
  if (auto ok = finite_non_negative("work_s", m.work_s()); !ok) return ok;
  return finite_non_negative("planning_time_s", m.planning_time_s());
}

Expected<void> validate(const msg::ServiceStatus& m) {
  if (auto ok = validate(m.header()); !ok) return ok;
  const std::string service = m.service().to_string();
  if (service.empty()) return invalid("service is empty");
  if (auto ok = printable("service", m.service()); !ok) return ok;
  if (auto ok = known("state", m.state()); !ok) return ok;
  if (auto ok = printable("detail", m.detail()); !ok) return ok;
  if (auto ok = max_size("outputs", m.outputs(), msg::kMaxOutputs); !ok) return ok;
  for (std::size_t i = 0; i < m.outputs().size(); ++i) {
    const std::string field = fmt::format("outputs[{}].topic", i);
    if (m.outputs()[i].topic().to_string().empty()) return invalid(field + " is empty");
    if (auto ok = printable(field, m.outputs()[i].topic()); !ok) return ok;
  }
  if (auto ok = max_size("stages", m.stages(), msg::kMaxStages); !ok) return ok;
  for (std::size_t i = 0; i < m.stages().size(); ++i) {
    const auto& s = m.stages()[i];
    const std::string field = fmt::format("stages[{}]", i);
    if (auto ok = printable(field + ".stage", s.stage()); !ok) return ok;
    if (auto ok = finite_non_negative(field + ".last_s", s.last_s()); !ok) return ok;
    if (auto ok = finite_non_negative(field + ".mean_s", s.mean_s()); !ok) return ok;
    if (auto ok = finite_non_negative(field + ".max_s", s.max_s()); !ok) return ok;
  }
  return {};
}

}  // namespace vantage::dds
