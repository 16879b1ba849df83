#include "dds_pipeline.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <unordered_map>

#include "vantage/core/drop_counter.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/dds/types.hpp"
#include "vantage/dds/wait_loop.hpp"
#include "vantage/logging/log.hpp"

namespace vantage::coordinator {
namespace {

using Clock = std::chrono::steady_clock;
double since_s(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

namespace names = dds::status_names;

// The last duration of the stage `name` that `status` reports, if any.
std::optional<double> stage_last(const msg::ServiceStatus& status, std::string_view name) {
  for (const auto& stage : status.stages()) {
    if (std::string_view(stage.stage().c_str()) == name && stage.count() > 0) return stage.last_s();
  }
  return std::nullopt;
}

struct ModelPointRecord {
  Eigen::Vector3f position;
  Eigen::Vector3f normal;
};

}  // namespace

struct DdsPipeline::State {
  dds::Writer<msg::ScanRequest> scan_requests;
  dds::Writer<msg::ViewPlanRequest> view_requests;
  dds::Writer<msg::PlanRequest> plan_requests;
  dds::Writer<msg::JointTrajectory> trajectories;
  dds::Reader<msg::JointState> joint_states;
  dds::Reader<msg::RangeImage> range_images;
  dds::Reader<msg::MapDelta> map_deltas;
  dds::Reader<msg::RegisteredScan> registered_scans;
  dds::Reader<msg::ModelUpdate> model_updates;
  dds::Reader<msg::ViewCandidates> view_candidates;
  dds::Reader<msg::PlanResult> plan_results;
  dds::Reader<msg::MotionResult> motion_results;
  dds::Reader<msg::ServiceStatus> statuses;

  std::optional<dds::JointStateData> joints;
  // Arrival of each scan's products, by scan sequence.
  std::unordered_map<std::uint64_t, Clock::time_point> image_arrival;
  std::unordered_map<std::uint64_t, std::pair<std::uint64_t, Clock::time_point>> map_version_of_scan;
  std::unordered_map<std::uint64_t, std::pair<msg::RegisteredScan, Clock::time_point>> registration_of_scan;
  std::uint64_t model_version = 0;
  std::unordered_map<std::uint32_t, ModelPointRecord> model;
  std::unordered_map<std::uint64_t, msg::ViewCandidates> candidates_by_request;
  std::unordered_map<std::uint64_t, msg::PlanResult> plans_by_request;
  std::unordered_map<std::uint64_t, msg::MotionResult> motions_by_request;
  std::map<std::string, msg::ServiceStatus> status_by_service;
  DropCounter dropped_replies, dropped_statuses;
};

// Bounds of the tables above (docs/bounds.md). The coordinator waits for one request and one scan
// at a time: a reply it did not ask for (another requester's, the scip driver's sweep checks, or a
// made-up id) is dropped, late ones to requests it gave up on are kept at most kMaxKeptReplies per
// table, the products of at most kMaxKeptScans scans (the latest), and at most kMaxServices statuses.
constexpr std::size_t kMaxKeptReplies = 16;
constexpr std::size_t kMaxKeptScans = 64;
constexpr std::size_t kMaxServices = 64;

template <typename Table>
void trim_oldest(Table& table, std::size_t max) {
  while (table.size() > max) {
    table.erase(std::min_element(table.begin(), table.end(), [](const auto& a, const auto& b) { return a.first < b.first; }));
  }
}

DdsPipeline::DdsPipeline(dds::Participant& participant, DdsPipelineOptions options, const kinematics::ArmModel* arm)
    : participant_(participant),
      options_(std::move(options)),
      arm_(arm),
      state_(std::make_unique<State>()),
      next_request_id_(std::max<std::uint64_t>(options_.first_request_id, 1)) {
  auto& s = *state_;
  s.scan_requests = participant_.writer(dds::topics::kScanRequest);
  s.view_requests = participant_.writer(dds::topics::kViewPlanRequest);
  s.plan_requests = participant_.writer(dds::topics::kPlanRequest);
  s.trajectories = participant_.writer(dds::topics::kTrajectory);
  s.joint_states = participant_.reader(dds::topics::kJointState);
  s.range_images = participant_.reader(dds::topics::kRangeImage);
  s.map_deltas = participant_.reader(dds::topics::kMapDelta);
  s.registered_scans = participant_.reader(dds::topics::kRegisteredScan);
  s.model_updates = participant_.reader(dds::topics::kModelUpdate);
  s.view_candidates = participant_.reader(dds::topics::kViewCandidates);
  s.plan_results = participant_.reader(dds::topics::kPlanResult);
  s.motion_results = participant_.reader(dds::topics::kMotionResult);
  s.statuses = participant_.reader(dds::topics::kStatus);
}

DdsPipeline::~DdsPipeline() = default;

bool DdsPipeline::stop_requested() const { return dds::stop_requested(); }

void DdsPipeline::pump() {
  auto& s = *state_;
  const auto now = Clock::now();
  while (auto m = s.joint_states.take()) {
    if (auto j = dds::from_msg(*m)) s.joints = *j;
  }
  while (auto m = s.range_images.take()) s.image_arrival.emplace(m->header().scan_sequence(), now);
  while (auto m = s.map_deltas.take()) {
    s.map_version_of_scan[m->header().scan_sequence()] = {m->new_version(), now};
  }
  while (auto m = s.registered_scans.take()) s.registration_of_scan[m->header().scan_sequence()] = {*m, now};
  trim_oldest(s.image_arrival, kMaxKeptScans);
  trim_oldest(s.map_version_of_scan, kMaxKeptScans);
  trim_oldest(s.registration_of_scan, kMaxKeptScans);
  while (auto m = s.model_updates.take()) {
    for (const auto& p : m->points()) {
      s.model[p.id()] = {Eigen::Vector3f(p.position_m()[0], p.position_m()[1], p.position_m()[2]),
                         Eigen::Vector3f(p.normal()[0], p.normal()[1], p.normal()[2])};
    }
    s.model_version = std::max<std::uint64_t>(s.model_version, m->model_version());
  }
  const auto keep_reply = [&](auto& table, auto&& reply, std::string_view topic) {
    const std::uint64_t id = reply.request_id();
    if (id < options_.first_request_id || id >= next_request_id_) {  // not ours (or the coordinator's before a restart)
      if (s.dropped_replies.count()) {
        logging::get("coordinator")->warn("a reply on {} to request {}, which this coordinator did not send, dropped ({} so far)",
                                          topic, id, s.dropped_replies.total());
      }
      return;
    }
    table[id] = std::move(reply);
    trim_oldest(table, kMaxKeptReplies);
  };
  while (auto m = s.view_candidates.take()) keep_reply(s.candidates_by_request, *m, dds::topics::kViewCandidates.name);
  while (auto m = s.plan_results.take()) keep_reply(s.plans_by_request, *m, dds::topics::kPlanResult.name);
  while (auto m = s.motion_results.take()) keep_reply(s.motions_by_request, *m, dds::topics::kMotionResult.name);
  while (auto m = s.statuses.take()) {
    auto name = m->service().to_string();
    if (!s.status_by_service.contains(name) && s.status_by_service.size() >= kMaxServices) {
      if (s.dropped_statuses.count()) {
        logging::get("coordinator")->warn("status of a {}th service '{}' dropped ({} so far)", kMaxServices + 1, name,
                                          s.dropped_statuses.total());
      }
      continue;
    }
    s.status_by_service[std::move(name)] = *m;
  }
}

template <typename Done>
bool DdsPipeline::wait_until(Done&& done, Seconds timeout) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(timeout);
  const auto& notifier = participant_.notifier();
  for (;;) {
    const std::uint64_t seen = notifier->count();
    pump();
    if (done()) return true;
    if (Clock::now() >= deadline || stop_requested()) return false;
    notifier->wait_for(seen, std::chrono::milliseconds(50));
  }
}

Expected<void> DdsPipeline::wait_for_services(Seconds timeout) {
  auto& s = *state_;
  // A service is ready once its loop runs and a writer is matched to each of its inputs (a scan
  // published before mapping's reader matched the sensor would be lost to it). Degraded is running
  // too: a coordinator started again mid-run finds registration so after a scan it refused.
  static constexpr std::string_view kServices[] = {names::kArm, names::kSensor, names::kMapping, names::kRegistration, names::kNbv, names::kMotion};
  const auto service_ready = [&](std::string_view name) {
    const auto it = s.status_by_service.find(std::string(name));
    const auto state = it == s.status_by_service.end() ? msg::kStateStarting : it->second.state();
    return (state == msg::kStateReady || state == msg::kStateBusy || state == msg::kStateDegraded) &&
           it->second.unmatched_inputs() == 0;
  };
  const auto every_service_ready = [&] { return std::all_of(std::begin(kServices), std::end(kServices), service_ready); };
  const auto all_matched = [&] {
    return s.scan_requests.matched() > 0 && s.view_requests.matched() > 0 && s.plan_requests.matched() > 0 &&
           s.trajectories.matched() > 0 && s.range_images.matched() > 0 && s.map_deltas.matched() > 0 &&
           s.registered_scans.matched() > 0 && s.view_candidates.matched() > 0 && s.plan_results.matched() > 0 &&
           s.motion_results.matched() > 0 && s.joints.has_value() && every_service_ready();
  };
  if (wait_until(all_matched, timeout)) {
    // Matching is asynchronous on both ends of a pair: a reader that sees its writer may not be
    // seen by that writer yet (what the writer publishes until then is not sent to it). Let the
    // writers' side settle too.
    wait_until([] { return false; }, Seconds(options_.discovery_settle_s));
    return {};
  }
  std::string missing;
  const auto note = [&](bool ok, std::string_view what) {
    if (!ok) missing += fmt::format("{}{}", missing.empty() ? "" : ", ", what);
  };
  note(s.scan_requests.matched() > 0 && s.range_images.matched() > 0, names::kSensor);
  note(s.map_deltas.matched() > 0, names::kMapping);
  note(s.registered_scans.matched() > 0, names::kRegistration);
  note(s.view_requests.matched() > 0 && s.view_candidates.matched() > 0, names::kNbv);
  note(s.plan_requests.matched() > 0 && s.plan_results.matched() > 0, names::kMotion);
  note(s.trajectories.matched() > 0 && s.motion_results.matched() > 0 && s.joints.has_value(), names::kArm);
  for (const std::string_view name : kServices) {
    const auto it = s.status_by_service.find(std::string(name));
    if (it == s.status_by_service.end()) note(false, fmt::format("{} status", name));
    else if (!service_ready(name))
      note(false, fmt::format("{} not ready ({} of its inputs unconnected)", name, it->second.unmatched_inputs()));
  }
  return fail(stop_requested() ? ErrorCode::kFailed : ErrorCode::kTimeout,
              "services not found on the domain: " + missing);
}

Expected<Joints> DdsPipeline::joints(Seconds timeout) {
  if (!wait_until([&] { return state_->joints.has_value(); }, timeout)) {
    return fail(ErrorCode::kTimeout, "no joint state from the arm");
  }
  return state_->joints->positions_rad;
}

Expected<Joints> DdsPipeline::joints_at_rest(Seconds timeout) {
  auto& s = *state_;
  std::optional<Clock::time_point> resting_since;
  const auto at_rest = [&] {
    const auto arm = s.status_by_service.find(std::string(names::kArm));
    if (arm == s.status_by_service.end() || arm->second.state() == msg::kStateBusy) {
      resting_since.reset();
      return false;
    }
    if (!resting_since) resting_since = Clock::now();
    return Clock::now() - *resting_since >= Seconds(1.0);
  };
  if (!wait_until(at_rest, timeout)) return fail(ErrorCode::kTimeout, "the arm did not come to rest");
  const std::uint64_t rest_ns = dds::now_ns();
  if (!wait_until([&] { return s.joints && s.joints->header.stamp_ns >= rest_ns; }, Seconds(5.0)))
    return fail(ErrorCode::kTimeout, "no joint state from the arm at rest");
  return s.joints->positions_rad;
}

std::uint64_t DdsPipeline::last_sequence_reported() {
  pump();
  std::uint64_t last = 0;
  for (const auto& [name, status] : state_->status_by_service) last = std::max<std::uint64_t>(last, status.last_sequence());
  return last;
}

Expected<ScanOutcome> DdsPipeline::scan(std::uint64_t sequence, Seconds timeout) {
  auto& s = *state_;
  msg::ScanRequest request;
  request.header(dds::make_header(options_.run_id, sequence, "world"));
  request.request_id(next_request_id_++);
  const auto start = Clock::now();
  if (auto ok = s.scan_requests.write(request); !ok) return std::unexpected(ok.error());

  const bool image = wait_until([&] { return s.image_arrival.contains(sequence); }, timeout);
  if (!image) return fail(ErrorCode::kTimeout, fmt::format("no range image for scan {}", sequence));
  const bool processed = wait_until(
      [&] {
        const auto reg = s.registration_of_scan.find(sequence);
        return s.map_version_of_scan.contains(sequence) && reg != s.registration_of_scan.end() &&
               s.model_version >= reg->second.first.model_version();
      },
      timeout);
  if (!processed) {
    return fail(ErrorCode::kTimeout,
                fmt::format("scan {} not processed in time (map: {}, registration: {})", sequence,
                            s.map_version_of_scan.contains(sequence) ? "done" : "missing",
                            s.registration_of_scan.contains(sequence) ? "done" : "missing"));
  }
  const auto image_at = s.image_arrival.at(sequence);
  const auto& [map_version, map_at] = s.map_version_of_scan.at(sequence);
  const auto& [registered, reg_at] = s.registration_of_scan.at(sequence);

  ScanOutcome out;
  out.sequence = sequence;
  out.map_version = map_version;
  // A scan held back earlier may be fused after this one: plan on the newest model there is.
  out.model_version = std::max<std::uint64_t>(registered.model_version(), s.model_version);
  out.registered = registered.status() == msg::kRegistrationOk || registered.status() == msg::kRegistrationFirstScan;
  if (!out.registered) out.registration_note = registered.reason().to_string();
  if (auto pose = dds::to_pose(registered.T_world_sensor())) out.T_world_sensor = *pose;
  out.scan_s = std::chrono::duration<double>(image_at - start).count();
  // The map update as the mapping service reports it (its integration alone) when it does, else
  // the arrival gap. Registration is timed by the arrival gap: from the image to its result, the
  // filtering, ICP and fusion together (the service reports only the last two).
  const auto mapping = s.status_by_service.find(std::string(names::kMapping));
  out.map_update_s = mapping != s.status_by_service.end()
                         ? stage_last(mapping->second, names::kStageIntegrate).value_or(std::chrono::duration<double>(map_at - image_at).count())
                         : std::chrono::duration<double>(map_at - image_at).count();
  out.registration_s = std::chrono::duration<double>(reg_at - image_at).count();
  if (!options_.out_dir.empty()) {
    if (auto saved = save_model_cloud(options_.out_dir / "model" / "views" / fmt::format("after_scan_{:03d}.ply", sequence)); !saved)
      logging::get("coordinator")->warn("the model cloud after scan {} was not saved: {}", sequence, saved.error().describe());
  }
  return out;
}

Expected<ViewPlan> DdsPipeline::plan_views(const ScanOutcome& scan, int top_k, double near_radius_m, Seconds timeout) {
  auto& s = *state_;
  msg::ViewPlanRequest request;
  const std::uint64_t id = next_request_id_++;
  request.header(dds::make_header(options_.run_id, scan.sequence, "world"));
  request.request_id(id);
  request.map_version(scan.map_version);
  request.model_version(scan.model_version);
  request.method(dds::to_msg(options_.method));
  request.top_k(static_cast<std::uint32_t>(top_k));
  request.time_budget_s(timeout.count());
  if (near_radius_m > 0.0) {
    request.near_position_m(dds::to_msg(Eigen::Vector3d(scan.T_world_sensor.translation())));
    request.near_radius_m(near_radius_m);
  }
  if (auto ok = s.view_requests.write(request); !ok) return std::unexpected(ok.error());
  if (!wait_until([&] { return s.candidates_by_request.contains(id); }, timeout)) {
    return fail(ErrorCode::kTimeout, fmt::format("no view candidates for request {}", id));
  }
  const msg::ViewCandidates reply = s.candidates_by_request.at(id);
  s.candidates_by_request.erase(id);
  ViewPlan plan;
  plan.targets = static_cast<int>(reply.target_count());
  plan.coverage_estimate = reply.coverage_estimate();
  plan.nbv_s = reply.planning_time_s();
  if (const auto nbv = s.status_by_service.find(std::string(names::kNbv)); nbv != s.status_by_service.end()) {
    plan.target_update_s = stage_last(nbv->second, names::kStageUpdateTargets).value_or(0.0);
  }
  if (reply.status() == msg::kViewPlanNoTargets) return plan;  // the model is complete
  if (reply.status() == msg::kViewPlanVersionUnavailable) {
    // nbv does not hold this scan's map, model or targets (say it was started again while the scan
    // went out, and never got its image): the coordinator scans again.
    return fail(ErrorCode::kVersionMismatch, fmt::format("nbv: {}", reply.reason().to_string()));
  }
  if (reply.status() != msg::kViewPlanOk && reply.status() != msg::kViewPlanNoCandidates) {
    return fail(ErrorCode::kFailed, fmt::format("nbv: {}: {}", dds::to_string(reply.status()), reply.reason().to_string()));
  }
  for (const auto& c : reply.candidates()) {
    auto pose = dds::to_pose(c.T_world_sensor());
    if (!pose) continue;  // validated already; a bad pose here would be a bug upstream
    plan.candidates.push_back({*pose, static_cast<int>(c.target_count()), c.overlap_fraction()});
  }
  return plan;
}

Expected<MotionPlan> DdsPipeline::plan_to_views(const Joints& start, const std::vector<ViewCandidate>& candidates,
                                                std::uint64_t map_version, Seconds timeout) {
  return plan(start, candidates, std::nullopt, map_version, timeout);
}

Expected<MotionPlan> DdsPipeline::plan_exploration(const Joints& start, const std::vector<ViewCandidate>& candidates,
                                                   std::uint64_t map_version, Seconds timeout, ExploreWeights weights) {
  return plan(start, candidates, weights, map_version, timeout);
}

Expected<MotionPlan> DdsPipeline::plan(const Joints& start, const std::vector<ViewCandidate>& candidates,
                                       std::optional<ExploreWeights> explore,
                                       std::uint64_t map_version, Seconds timeout) {
  auto& s = *state_;
  msg::PlanRequest request;
  const std::uint64_t id = next_request_id_++;
  request.header(dds::make_header(options_.run_id, 0, "world"));
  request.request_id(id);
  request.start_rad(dds::to_array(start));
  request.mode(explore ? dds::to_msg(*explore) : msg::kPlanToViews);
  for (std::size_t i = 0; i < candidates.size() && i < msg::kMaxPlanGoals; ++i) {
    msg::PlanGoal goal;
    goal.T_world_sensor(dds::to_msg(candidates[i].T_world_sensor));
    goal.roll_free(true);
    request.goals().push_back(goal);
  }
  request.map_version(map_version);
  request.time_budget_s(timeout.count());
  if (auto ok = s.plan_requests.write(request); !ok) return std::unexpected(ok.error());
  // The budget is the planner's; the reply may also wait for the map version (the motion
  // service's max_version_wait_s, 10 s) and behind the roadmap's update to it.
  if (!wait_until([&] { return s.plans_by_request.contains(id); }, timeout + Seconds(15.0))) {
    return fail(ErrorCode::kTimeout, fmt::format("no plan result for request {}", id));
  }
  const msg::PlanResult reply = s.plans_by_request.at(id);
  s.plans_by_request.erase(id);
  MotionPlan plan;
  plan.status = dds::from_msg(reply.status());
  plan.reason = reply.reason().to_string();
  if (plan.status != PlanStatus::kOk && !reply.goal_results().empty()) {
    // Keep the per-goal reasons short: the first few say enough.
    for (std::size_t i = 0; i < reply.goal_results().size() && i < 3; ++i) {
      plan.reason += fmt::format("{}goal {}: {}", plan.reason.empty() ? "" : "; ", i,
                                 reply.goal_results()[i].reason().to_string());
    }
  }
  plan.chosen_candidate = static_cast<int>(reply.chosen_goal_index());
  for (std::size_t i = 0; i < reply.goal_results().size() && i < candidates.size(); ++i) {
    const auto f = reply.goal_results()[i].failure();
    if (f == msg::kGoalNoIk || f == msg::kGoalInCollision) plan.infeasible_candidates.push_back(static_cast<int>(i));
  }
  plan.path_search_s = reply.planning_time_s();
  plan.work_s = reply.work_s();
  if (auto goal = dds::to_pose(reply.goal_T_world_sensor())) plan.goal_T_world_sensor = *goal;
  for (const auto& p : reply.trajectory()) {
    plan.trajectory.points.push_back(dds::to_joints(p.positions_rad()));
    plan.trajectory.time_from_start_s.push_back(p.time_from_start_s());
  }
  for (std::size_t k = 1; k < plan.trajectory.points.size(); ++k) {
    const auto& a = plan.trajectory.points[k - 1];
    const auto& b = plan.trajectory.points[k];
    for (int j = 0; j < kNumJoints; ++j) plan.joint_path_rad += std::abs(b[j] - a[j]);
    if (arm_ != nullptr) plan.cartesian_path_m += (arm_->forward(b).translation() - arm_->forward(a).translation()).norm();
  }
  if (const auto motion = s.status_by_service.find(std::string(names::kMotion)); motion != s.status_by_service.end()) {
    // The roadmap update for the latest delta is reported in the motion service's status.
    plan.roadmap_update_s = stage_last(motion->second, names::kStageRoadmapUpdate).value_or(0.0);
  }
  return plan;
}

Expected<MotionOutcome> DdsPipeline::execute(const Trajectory& trajectory, Seconds timeout) {
  auto& s = *state_;
  msg::JointTrajectory message;
  const std::uint64_t id = next_request_id_++;
  message.header(dds::make_header(options_.run_id, 0, "world"));
  message.request_id(id);
  for (std::size_t k = 0; k < trajectory.points.size() && k < msg::kMaxTrajectoryPoints; ++k) {
    msg::TrajectoryPoint p;
    p.positions_rad(dds::to_array(trajectory.points[k]));
    p.time_from_start_s(trajectory.time_from_start_s.at(k));
    message.points().push_back(p);
  }
  const auto start = Clock::now();
  if (auto ok = s.trajectories.write(message); !ok) return std::unexpected(ok.error());
  const double duration = trajectory.time_from_start_s.empty() ? 0.0 : trajectory.time_from_start_s.back();
  // A trajectory sent while the arm was down (an arm_sim killed at rest and started again) never
  // reaches the new process, which would wait for nothing. An arm that reports ready, its inputs
  // connected, for a second on end, 3 s or more after the trajectory went out and never busy with
  // it, did not get it: it goes again (at most 3 times). One the arm was executing when it died is
  // answered by the new process as interrupted (services/arm_sim).
  auto sent = start;
  int resends = 0;
  std::optional<Clock::time_point> ready_since;
  const auto lost = [&] {
    const auto arm = s.status_by_service.find(std::string(names::kArm));
    if (resends >= 3 || arm == s.status_by_service.end()) return false;
    if (arm->second.state() == msg::kStateBusy) sent = Clock::time_point::max();  // it has it: never again
    const bool ready = arm->second.state() == msg::kStateReady && arm->second.unmatched_inputs() == 0;
    if (sent == Clock::time_point::max() || !ready || Clock::now() < sent + Seconds(3.0)) {
      ready_since.reset();
      return false;
    }
    if (!ready_since) ready_since = Clock::now();
    return Clock::now() - *ready_since >= Seconds(1.0);
  };
  const auto deadline = start + std::chrono::duration_cast<Clock::duration>(timeout + Seconds(duration));
  for (;;) {
    const bool answered = wait_until([&] { return s.motions_by_request.contains(id) || lost(); },
                                     std::chrono::duration<double>(deadline - Clock::now()));
    if (!answered) return fail(ErrorCode::kTimeout, fmt::format("no motion result for trajectory {}", id));
    if (s.motions_by_request.contains(id)) break;
    ++resends;
    logging::get("coordinator")->warn("trajectory {}: the arm is ready and never started it (lost while it was down?): sent again ({} of 3)",
                                      id, resends);
    if (auto ok = s.trajectories.write(message); !ok) return std::unexpected(ok.error());
    sent = Clock::now();
    ready_since.reset();
  }
  const msg::MotionResult reply = s.motions_by_request.at(id);
  s.motions_by_request.erase(id);
  MotionOutcome out;
  out.reached = reply.outcome() == msg::kMotionReached;
  out.collision = reply.outcome() == msg::kMotionCollision;
  out.reason = reply.reason().to_string();
  out.final_joints = dds::to_joints(reply.final_positions_rad());
  out.motion_s = since_s(start);
  // The next scan starts from the joints the arm measured after this motion.
  wait_until([&] { return s.joints && s.joints->header.stamp_ns >= reply.header().stamp_ns(); }, Seconds(2.0));
  if (s.joints) out.final_joints = s.joints->positions_rad;
  return out;
}

std::size_t DdsPipeline::model_point_count() const { return state_->model.size(); }

Expected<void> DdsPipeline::save_model_cloud(const std::filesystem::path& file) const {
  std::error_code ec;
  std::filesystem::create_directories(file.parent_path(), ec);
  std::ofstream out(file, std::ios::binary);
  if (!out) return fail(ErrorCode::kIoError, "cannot write " + file.string());
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << state_->model.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
         "property float nz\nend_header\n";
  for (const auto& [id, p] : state_->model) {
    out.write(reinterpret_cast<const char*>(p.position.data()), 3 * sizeof(float));
    out.write(reinterpret_cast<const char*>(p.normal.data()), 3 * sizeof(float));
  }
  return {};
}

}  // namespace vantage::coordinator
