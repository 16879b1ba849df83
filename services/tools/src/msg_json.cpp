#include "vantage/tools/msg_json.hpp"

#include <cmath>
#include <functional>
#include <map>

#include "vantage/tools/cdr.hpp"

namespace vantage::tools {
namespace {

using json = nlohmann::ordered_json;

json num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}
json num(float v) { return num(static_cast<double>(v)); }
json u64(std::uint64_t v, const JsonOptions& o) { return o.style == JsonStyle::kExact ? json(std::to_string(v)) : json(v); }
template <std::size_t N>
json str(const eprosima::fastrtps::fixed_string<N>& s) {
  return s.to_string();
}

/// An enum by enumerator name (kHuman) or number (kExact, and for a value the IDL does not have).
template <typename E, std::size_t N>
json en(E v, const char* const (&names)[N], const JsonOptions& o) {
  const auto i = static_cast<std::uint32_t>(v);
  if (o.style == JsonStyle::kExact || i >= N) return i;
  return names[i];
}

/// A sequence or array; in kHuman a long one is its length and first elements unless `full`.
template <typename Seq, typename F>
json arr(const Seq& seq, F&& each, const JsonOptions& o) {
  const std::size_t n = seq.size();
  const bool summarise = o.style == JsonStyle::kHuman && !o.full && n > o.summarise_above;
  json out = json::array();
  const std::size_t shown = summarise ? o.preview : n;
  for (std::size_t i = 0; i < shown && i < n; ++i) out.push_back(each(seq[i]));
  if (!summarise) return out;
  return json{{"length", n}, {"first", std::move(out)}};
}
auto as_num = [](auto v) { return num(v); };
auto as_int = [](auto v) { return json(v); };

constexpr const char* kAngularModel[] = {"kEquidistantCone"};
constexpr const char* kMotionOutcome[] = {"kMotionReached", "kMotionCollision", "kMotionRejected"};
constexpr const char* kMapEncoding[] = {"kMapEncodingVmd1"};
constexpr const char* kRegistrationStatus[] = {"kRegistrationOk",         "kRegistrationFirstScan",
                                               "kRegistrationNotConverged", "kRegistrationLowOverlap",
                                               "kRegistrationBadInput",   "kRegistrationFailed"};
constexpr const char* kViewPlanMethod[] = {"kMethodPaper", "kMethodBruteForce", "kMethodUnknownVolume", "kMethodRandom"};
constexpr const char* kViewPlanStatus[] = {"kViewPlanOk",      "kViewPlanNoTargets",  "kViewPlanNoCandidates",
                                           "kViewPlanVersionUnavailable", "kViewPlanTimeout", "kViewPlanBadRequest",
                                           "kViewPlanFailed"};
constexpr const char* kPlanMode[] = {"kPlanToViews", "kPlanExplore", "kPlanExploreForViews", "kPlanSweep"};
constexpr const char* kPlanStatus[] = {"kPlanOk",          "kPlanNoIk",          "kPlanAllGoalsInCollision",
                                       "kPlanUnreachable", "kPlanTimeout",       "kPlanBadRequest",
                                       "kPlanVersionUnavailable", "kPlanStartInCollision", "kPlanFailed",
                                       "kPlanNothingToExplore", "kPlanGoalsUnknown"};
constexpr const char* kGoalFailure[] = {"kGoalChosen",     "kGoalNoIk",       "kGoalInCollision",
                                        "kGoalInUnknown",  "kGoalUnreachable", "kGoalNotTried"};
constexpr const char* kServiceState[] = {"kStateStarting", "kStateReady",    "kStateBusy",
                                         "kStateDegraded", "kStateStopping", "kStateFailed"};

json header(const msg::Header& h, const JsonOptions& o) {
  return {{"run_id", str(h.run_id())},
          {"scan_sequence", u64(h.scan_sequence(), o)},
          {"stamp_ns", u64(h.stamp_ns(), o)},
          {"frame_id", str(h.frame_id())}};
}
json vec3(const msg::Vector3& v) { return {{"x", num(v.x())}, {"y", num(v.y())}, {"z", num(v.z())}}; }
json pose(const msg::Pose& p) {
  const auto& q = p.orientation();
  return {{"position", vec3(p.position())},
          {"orientation", {{"x", num(q.x())}, {"y", num(q.y())}, {"z", num(q.z())}, {"w", num(q.w())}}}};
}
json trajectory_point(const msg::TrajectoryPoint& p, const JsonOptions& o) {
  return {{"positions_rad", arr(p.positions_rad(), as_num, o)},
          {"velocities_rad_s", arr(p.velocities_rad_s(), as_num, o)},
          {"time_from_start_s", num(p.time_from_start_s())}};
}
json grid(const msg::GridSpec& g, const JsonOptions& o) {
  return {{"origin_m", vec3(g.origin_m())}, {"voxel_m", num(g.voxel_m())}, {"dims", arr(g.dims(), as_int, o)}};
}

/// The registry: schema name -> decoder.
using Decoder = std::function<Expected<json>(std::span<const std::byte>, const JsonOptions&)>;

template <typename T>
Decoder decoder() {
  return [](std::span<const std::byte> bytes, const JsonOptions& o) -> Expected<json> {
    auto m = from_cdr<T>(bytes);
    if (!m) return std::unexpected(m.error());
    return to_json(*m, o);
  };
}

const std::map<std::string, Decoder, std::less<>>& registry() {
  static const std::map<std::string, Decoder, std::less<>> r = {
      {"vantage::msg::JointState", decoder<msg::JointState>()},
      {"vantage::msg::JointTrajectory", decoder<msg::JointTrajectory>()},
      {"vantage::msg::MotionResult", decoder<msg::MotionResult>()},
      {"vantage::msg::ScanRequest", decoder<msg::ScanRequest>()},
      {"vantage::msg::RangeImage", decoder<msg::RangeImage>()},
      {"vantage::msg::MapDelta", decoder<msg::MapDelta>()},
      {"vantage::msg::MapSnapshot", decoder<msg::MapSnapshot>()},
      {"vantage::msg::RegisteredScan", decoder<msg::RegisteredScan>()},
      {"vantage::msg::ModelUpdate", decoder<msg::ModelUpdate>()},
      {"vantage::msg::ViewPlanRequest", decoder<msg::ViewPlanRequest>()},
      {"vantage::msg::ViewCandidates", decoder<msg::ViewCandidates>()},
      {"vantage::msg::PlanRequest", decoder<msg::PlanRequest>()},
      {"vantage::msg::PlanResult", decoder<msg::PlanResult>()},
      {"vantage::msg::ServiceStatus", decoder<msg::ServiceStatus>()},
  };
  return r;
}

}  // namespace

json to_json(const msg::JointState& m, const JsonOptions& o) {
  return {{"header", header(m.header(), o)},
          {"positions_rad", arr(m.positions_rad(), as_num, o)},
          {"velocities_rad_s", arr(m.velocities_rad_s(), as_num, o)}};
}

json to_json(const msg::JointTrajectory& m, const JsonOptions& o) {
  return {{"header", header(m.header(), o)},
          {"request_id", u64(m.request_id(), o)},
          {"plan_request_id", u64(m.plan_request_id(), o)},
          {"points", arr(m.points(), [&](const auto& p) { return trajectory_point(p, o); }, o)}};
}

json to_json(const msg::MotionResult& m, const JsonOptions& o) {
  return {{"header", header(m.header(), o)},
          {"request_id", u64(m.request_id(), o)},
          {"outcome", en(m.outcome(), kMotionOutcome, o)},
          {"reason", str(m.reason())},
          {"final_positions_rad", arr(m.final_positions_rad(), as_num, o)},
          {"duration_s", num(m.duration_s())}};
}

json to_json(const msg::ScanRequest& m, const JsonOptions& o) {
  return {{"header", header(m.header(), o)}, {"request_id", u64(m.request_id(), o)}};
}

json to_json(const msg::RangeImage& m, const JsonOptions& o) {
  return {{"header", header(m.header(), o)},
          {"request_id", u64(m.request_id(), o)},
          {"width", m.width()},
          {"height", m.height()},
          {"angular_model", en(m.angular_model(), kAngularModel, o)},
          {"fov_rad", num(m.fov_rad())},
          {"min_range_m", num(m.min_range_m())},
          {"max_range_m", num(m.max_range_m())},
          {"ranges_m", arr(m.ranges_m(), as_num, o)},
          {"T_world_sensor", pose(m.T_world_sensor())},
          {"joints_rad", arr(m.joints_rad(), as_num, o)}};
}

json to_json(const msg::MapDelta& m, const JsonOptions& o) {
  return {{"header", header(m.header(), o)},
          {"base_version", u64(m.base_version(), o)},
          {"new_version", u64(m.new_version(), o)},
          {"grid", grid(m.grid(), o)},
          {"encoding", en(m.encoding(), kMapEncoding, o)},
          {"change_count", m.change_count()},
          {"payload", arr(m.payload(), as_int, o)}};
}

json to_json(const msg::MapSnapshot& m, const JsonOptions& o) {
  return {{"header", header(m.header(), o)},
          {"version", u64(m.version(), o)},
          {"grid", grid(m.grid(), o)},
          {"encoding", en(m.encoding(), kMapEncoding, o)},
          {"change_count", m.change_count()},
          {"payload", arr(m.payload(), as_int, o)}};
}

json to_json(const msg::RegisteredScan& m, const JsonOptions& o) {
  return {{"header", header(m.header(), o)},
          {"status", en(m.status(), kRegistrationStatus, o)},
          {"reason", str(m.reason())},
          {"T_world_sensor", pose(m.T_world_sensor())},
          {"fitness_rmse_m", num(m.fitness_rmse_m())},
          {"inlier_fraction", num(m.inlier_fraction())},
          {"model_version", u64(m.model_version(), o)}};
}

json to_json(const msg::ModelUpdate& m, const JsonOptions& o) {
  auto point = [&](const msg::ModelPoint& p) {
    return json{{"id", p.id()}, {"position_m", arr(p.position_m(), as_num, o)}, {"normal", arr(p.normal(), as_num, o)}};
  };
  return {{"header", header(m.header(), o)},
          {"base_model_version", u64(m.base_model_version(), o)},
          {"model_version", u64(m.model_version(), o)},
          {"points", arr(m.points(), point, o)}};
}

json to_json(const msg::ViewPlanRequest& m, const JsonOptions& o) {
  auto target = [](const msg::ViewTarget& t) { return json{{"position_m", vec3(t.position_m())}, {"normal", vec3(t.normal())}}; };
  return {{"header", header(m.header(), o)},
          {"request_id", u64(m.request_id(), o)},
          {"map_version", u64(m.map_version(), o)},
          {"model_version", u64(m.model_version(), o)},
          {"method", en(m.method(), kViewPlanMethod, o)},
          {"top_k", m.top_k()},
          {"targets", arr(m.targets(), target, o)},
          {"time_budget_s", num(m.time_budget_s())},
          {"near_position_m", vec3(m.near_position_m())},
          {"near_radius_m", num(m.near_radius_m())}};
}

json to_json(const msg::ViewCandidates& m, const JsonOptions& o) {
  auto candidate = [](const msg::ViewCandidate& c) {
    return json{{"T_world_sensor", pose(c.T_world_sensor())},
                {"viewing_axis", vec3(c.viewing_axis())},
                {"roll_free", c.roll_free()},
                {"score", num(c.score())},
                {"target_count", c.target_count()},
                {"overlap_fraction", num(c.overlap_fraction())}};
  };
  return {{"header", header(m.header(), o)},
          {"request_id", u64(m.request_id(), o)},
          {"status", en(m.status(), kViewPlanStatus, o)},
          {"reason", str(m.reason())},
          {"map_version", u64(m.map_version(), o)},
          {"model_version", u64(m.model_version(), o)},
          {"target_count", m.target_count()},
          {"coverage_estimate", num(m.coverage_estimate())},
          {"candidates", arr(m.candidates(), candidate, o)},
          {"planning_time_s", num(m.planning_time_s())}};
}

json to_json(const msg::PlanRequest& m, const JsonOptions& o) {
  auto goal = [](const msg::PlanGoal& g) { return json{{"T_world_sensor", pose(g.T_world_sensor())}, {"roll_free", g.roll_free()}}; };
  return {{"header", header(m.header(), o)},
          {"request_id", u64(m.request_id(), o)},
          {"start_rad", arr(m.start_rad(), as_num, o)},
          {"mode", en(m.mode(), kPlanMode, o)},
          {"goals", arr(m.goals(), goal, o)},
          {"map_version", u64(m.map_version(), o)},
          {"time_budget_s", num(m.time_budget_s())}};
}

json to_json(const msg::PlanResult& m, const JsonOptions& o) {
  auto goal_result = [&](const msg::GoalResult& g) {
    return json{{"failure", en(g.failure(), kGoalFailure, o)}, {"reason", str(g.reason())}};
  };
  return {{"header", header(m.header(), o)},
          {"request_id", u64(m.request_id(), o)},
          {"status", en(m.status(), kPlanStatus, o)},
          {"reason", str(m.reason())},
          {"chosen_goal_index", m.chosen_goal_index()},
          {"goal_T_world_sensor", pose(m.goal_T_world_sensor())},
          {"trajectory", arr(m.trajectory(), [&](const auto& p) { return trajectory_point(p, o); }, o)},
          {"goal_results", arr(m.goal_results(), goal_result, o)},
          {"map_version", u64(m.map_version(), o)},
          {"planning_time_s", num(m.planning_time_s())},
          {"work_s", num(m.work_s())}};
}

json to_json(const msg::ServiceStatus& m, const JsonOptions& o) {
  auto output = [](const msg::OutputMatch& x) { return json{{"topic", str(x.topic())}, {"matched_readers", x.matched_readers()}}; };
  auto stage = [&](const msg::StageTiming& s) {
    return json{{"stage", str(s.stage())},
                {"last_s", num(s.last_s())},
                {"mean_s", num(s.mean_s())},
                {"max_s", num(s.max_s())},
                {"count", u64(s.count(), o)}};
  };
  return {{"header", header(m.header(), o)},
          {"service", str(m.service())},
          {"state", en(m.state(), kServiceState, o)},
          {"detail", str(m.detail())},
          {"last_sequence", u64(m.last_sequence(), o)},
          {"map_version", u64(m.map_version(), o)},
          {"model_version", u64(m.model_version(), o)},
          {"processed_count", u64(m.processed_count(), o)},
          {"rejected_count", u64(m.rejected_count(), o)},
          {"unmatched_inputs", m.unmatched_inputs()},
          {"outputs", arr(m.outputs(), output, o)},
          {"stages", arr(m.stages(), stage, o)}};
}

std::vector<std::string> message_types() {
  std::vector<std::string> out;
  for (const auto& [name, d] : registry()) out.push_back(name);
  return out;
}

bool is_message_type(std::string_view type_name) { return registry().contains(type_name); }

Expected<nlohmann::ordered_json> cdr_to_json(std::string_view type_name, std::span<const std::byte> payload,
                                     const JsonOptions& options) {
  auto it = registry().find(type_name);
  if (it == registry().end()) {
    return fail(ErrorCode::kNotFound, fmt::format("unknown schema '{}': not a Vantage message type of this build",
                                                  type_name));
  }
  return it->second(payload, options);
}

}  // namespace vantage::tools
