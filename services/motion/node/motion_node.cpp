#include "motion_node.hpp"

#include <numbers>

#include <fmt/format.h>

#include <map>
#include <string_view>

#include "vantage/dds/convert.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/logging/log.hpp"
#include "vantage/robot/robot.hpp"

namespace vantage::motion_node {
namespace {

using Clock = std::chrono::steady_clock;

map::GridSpec grid_of(const scene::Workspace& w) {
  map::GridSpec g;
  g.origin_m = w.origin_m;
  g.voxel_m = w.voxel_m;
  g.dims = w.dims();
  return g;
}

msg::GoalFailure goal_failure(motion::PlanStatus s) {
  switch (s) {
    case motion::PlanStatus::kOk: return msg::kGoalChosen;
    case motion::PlanStatus::kNoIk: return msg::kGoalNoIk;
    case motion::PlanStatus::kGoalsInCollision: return msg::kGoalInCollision;
    case motion::PlanStatus::kGoalsUnknown: return msg::kGoalInUnknown;
    case motion::PlanStatus::kUnreachable: return msg::kGoalUnreachable;
    default: return msg::kGoalNotTried;
  }
}

// "<lead>12 no IK, 30 goals unknown, 5 in collision" over the candidates that failed: what kept
// the first views out of reach (empty when none failed).
std::string tally_failures(const std::vector<motion::CandidateReport>& candidates, std::string_view lead) {
  std::map<motion::PlanStatus, int> n;
  for (const auto& c : candidates)
    if (c.status != motion::PlanStatus::kOk) ++n[c.status];
  std::string out;
  for (const auto& [status, count] : n)
    out += fmt::format("{}{} {}", out.empty() ? lead : ", ", count, motion::to_string(status));
  return out;
}

}  // namespace

MotionNode::MotionNode(dds::Participant& participant, const scene::SceneSetup& setup, const NodeSettings& settings)
    : settings_(settings),
      setup_(setup),
      arm_(robot::make_arm(setup.robot, setup.file)),
      robot_(arm_),
      replica_(grid_of(setup.workspace)),
      checker_(replica_.map(), robot_),
      clock_(settings.deterministic),
      roadmap_(checker_, arm_.limits().lower_rad, arm_.limits().upper_rad, settings.roadmap, clock_),
      planner_(arm_, checker_, roadmap_, setup.sensor.spec, settings.planner),
      deltas_(participant.reader(dds::topics::kMapDelta)),
      snapshots_(participant.reader(dds::topics::kMapSnapshot)),
      requests_(participant.reader(dds::topics::kPlanRequest)),
      results_(participant.writer(dds::topics::kPlanResult)),
      loop_(participant),
      status_(participant, std::string(dds::status_names::kMotion), settings.run_id) {
  status_.watch(deltas_);
  status_.watch(snapshots_);
  status_.watch(requests_);
  status_.watch_output(results_);
  {
    auto timer = status_.time("roadmap_init");
    const auto stats = roadmap_.initialize();
    logging::get("motion")->info("roadmap: {} samples placed in {:.3f} s (all wait: the map is unknown)",
                                 roadmap_.sample_count(), stats.seconds);
  }
  loop_.on(deltas_, [this](msg::MapDelta&& m) { on_delta(std::move(m)); });
  loop_.on(snapshots_, [this](msg::MapSnapshot&& m) { on_snapshot(std::move(m)); });
  loop_.on(requests_, [this](msg::PlanRequest&& m) { on_request(std::move(m)); });
  loop_.every(std::chrono::milliseconds(50), [this] { serve_pending(); }, "pending");
  status_.attach(loop_);
}

void MotionNode::run() {
  status_.set_state(msg::kStateReady);
  logging::get("motion")->info("ready");
  loop_.run();
  status_.set_state(msg::kStateStopping);
}

std::string MotionNode::work_note(double work_s) const {
  return clock_.deterministic() ? fmt::format(" (work {:.3f} s)", work_s) : "";
}

void MotionNode::on_delta(msg::MapDelta&& message) {
  auto log = logging::get("motion");
  auto delta = map::decode(std::span<const std::uint8_t>(message.payload().data(), message.payload().size()),
                           replica_.map().spec().voxel_count());
  if (!delta) {
    log->warn("map delta rejected: {}", delta.error().describe());
    return;
  }
  // The checker summarises the change against the old states, so: summarise, apply, refresh, update.
  const bool in_order = delta->base_version == replica_.version();
  motion::BrickChange change;
  if (in_order) change = checker_.summarize(*delta);
  auto outcome = replica_.on_delta(std::move(*delta));
  if (!outcome) {
    log->warn("map delta not applied: {}", outcome.error().describe());
    return;
  }
  if (*outcome == map::MapReplica::Outcome::kApplied && in_order) {
    const auto start = Clock::now();
    checker_.refresh(change);
    const auto stats = roadmap_.update(change);
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    status_.record(std::string(dds::status_names::kStageRoadmapUpdate), seconds);
    log->info("map {}: roadmap updated in {:.1f} ms{} (map checker {:.1f} ms, triage {:.1f} ms over {} of {} watches; "
              "{} nodes added, {} lost, {} samples dropped; {} samples ({} deferred), {} edges checked ({} free) in {:.1f} ms, {} deferred, {} edge "
              "self-collision checks, {} free items suspect, {} free edges of them left untested)",
              replica_.version(), 1e3 * seconds, work_note(stats.work_s), 1e3 * (seconds - stats.seconds), 1e3 * stats.triage_s,
              stats.watches_scanned, stats.watches, stats.nodes_added, stats.nodes_lost, stats.samples_dropped,
              stats.samples_checked, stats.samples_deferred, stats.edges_checked, stats.free_edges_checked,
              1e3 * stats.edge_checks_s,
              stats.edges_deferred, stats.self_checked, stats.free_items_suspect, stats.free_edges_untested);
  } else if (*outcome == map::MapReplica::Outcome::kHeld) {
    log->warn("map version gap (have {}, delta from {}): waiting for a snapshot", replica_.version(),
              message.base_version());
    if (kept_snapshot_) {  // deterministic mode: the snapshot kept for a gap
      msg::MapSnapshot kept = std::move(*kept_snapshot_);
      kept_snapshot_.reset();
      on_snapshot(std::move(kept));
    }
  }
  status_.set_versions(replica_.version(), 0);
  serve_pending();
}

void MotionNode::on_snapshot(msg::MapSnapshot&& message) {
  // Deterministic mode: a replica that misses no delta takes no snapshot, only keeps the latest
  // for a gap. Whether a snapshot or the delta to the same version came first is timing (at start
  // the empty map's snapshot and the seed delta race), and a snapshot rebuilds the roadmap where
  // the delta updates it: with the rule, both orders end in the same roadmap.
  if (settings_.deterministic && !replica_.needs_snapshot()) {
    kept_snapshot_ = std::move(message);
    return;
  }
  auto outcome = replica_.on_snapshot(std::span<const std::uint8_t>(message.payload().data(), message.payload().size()));
  if (!outcome) {
    logging::get("motion")->warn("map snapshot rejected: {}", outcome.error().describe());
    return;
  }
  if (*outcome == map::MapReplica::Outcome::kLoaded) {
    const auto start = Clock::now();
    checker_.refresh_all();
    roadmap_.rebuild();
    status_.record(std::string(dds::status_names::kStageRoadmapUpdate), std::chrono::duration<double>(Clock::now() - start).count());
    logging::get("motion")->info("map snapshot {} loaded; roadmap rebuilt", replica_.version());
    status_.set_versions(replica_.version(), 0);
  }
  serve_pending();
}

void MotionNode::on_request(msg::PlanRequest&& request) {
  // (A request without the goals its mode needs never gets here: vantage::dds::validate drops it.)
  // The budget is the planner's: a short one (what the iteration has left) must not give up on a
  // map version that is still on its way.
  const double wait = settings_.max_version_wait_s;
  if (pending_.size() >= settings_.max_pending_requests) {
    const std::string reason = fmt::format("refused: {} requests already wait for a map version (have {})",
                                           pending_.size(), replica_.version());
    status_.count_dropped();
    if (refused_.count()) {
      logging::get("motion")->warn("plan request {} refused ({} so far): {}", request.request_id(), refused_.total(),
                                   reason);
    }
    reply_status(request, msg::kPlanVersionUnavailable, reason, false);
    return;
  }
  pending_.push_back({std::move(request), Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                              std::chrono::duration<double>(wait))});
  serve_pending();
}

void MotionNode::serve_pending() {
  while (!pending_.empty()) {
    const Pending& p = pending_.front();
    // Plan on the requested map version or a newer one (more known free space is never less safe).
    if (replica_.version() >= p.request.map_version() && !replica_.needs_snapshot()) {
      const msg::PlanRequest request = p.request;
      pending_.pop_front();
      answer(request);
    } else if (Clock::now() >= p.deadline) {
      const msg::PlanRequest request = p.request;
      pending_.pop_front();
      reply_status(request, msg::kPlanVersionUnavailable,
                   fmt::format("map version {} not received in time (have {})", request.map_version(),
                               replica_.version()));
    } else {
      return;  // requests are served in order
    }
  }
}

void MotionNode::reply_status(const msg::PlanRequest& request, msg::PlanStatus status, const std::string& reason, bool log) {
  msg::PlanResult result;
  result.header(dds::make_header(settings_.run_id, request.header().scan_sequence(), "world"));
  result.request_id(request.request_id());
  result.status(status);
  result.reason(reason.substr(0, 255));
  result.chosen_goal_index(-1);
  result.map_version(replica_.version());
  for (std::size_t i = 0; i < request.goals().size(); ++i) {
    msg::GoalResult g;
    g.failure(msg::kGoalNotTried);
    result.goal_results().push_back(g);
  }
  if (log) logging::get("motion")->warn("request {}: {}", request.request_id(), reason);
  if (auto ok = results_.write(result); !ok)
    logging::get("motion")->error("request {}: the refusal was not sent: {}", request.request_id(), ok.error().describe());
}

void MotionNode::work_while_moving(std::uint64_t request_id, const motion::Plan& plan, double motion_s) {
  // Nothing arrives for this service until the arm has moved and scanned: what fits in the motion
  // is off the next iteration's critical path. First RRTConnect to the better views' goals the
  // roadmap did not reach (part of the time); then, since exploration views come in runs, the
  // roadmap is densified where the arm will be, ahead of the next request from there; then the
  // edge checks that roadmap updates had no time for.
  // The deadlines are on the work clock: in deterministic mode the motion's duration buys a fixed
  // amount of work, however long it takes (the next delta then waits for it).
  const auto start = Clock::now();
  const auto w0 = clock_.now();
  const auto after = [&](double s) { return w0 + WorkClock::seconds(s); };
  const auto until = after(motion_s);
  // The next request, from where the arm stops, will likely ask for those views again.
  motion::ConnectStats connect;
  if (!unreached_goals_.empty() && settings_.connect_share > 0.0) {
    connect = planner_.connect_goals(plan.path.back(), unreached_goals_, after(settings_.connect_share * motion_s));
    unreached_goals_.clear();
  }
  const auto densifying = Clock::now();
  const bool prepared = !plan.exploration || planner_.prepare_exploration_from(plan.path.back(), until);
  const auto densified = Clock::now();
  const std::size_t deferred = roadmap_.deferred_edges(), deferred_samples = roadmap_.deferred_samples();
  const auto stats = roadmap_.work_deferred(until);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  status_.record("roadmap_while_moving", seconds);
  if (plan.exploration || deferred > 0 || deferred_samples > 0 || connect.tried > 0) {
    logging::get("motion")->info(
        "request {}: while the arm moves ({:.2f} s): {} of {} unreached goals connected ({} samples) in {:.3f} s, "
        "roadmap densified in {:.3f} s{}, {} of {} deferred edges and {} of {} samples checked in {:.3f} s; {} watches{}",
        request_id, motion_s, connect.connected, connect.tried, connect.samples, connect.seconds,
        std::chrono::duration<double>(densified - densifying).count(), prepared ? "" : " (cut short)",
        stats.edges_checked, deferred, stats.samples_checked, deferred_samples, stats.seconds, stats.watches,
        clock_.deterministic() ? fmt::format("; work {:.3f} s of {:.3f} s", std::chrono::duration<double>(clock_.now() - w0).count(), motion_s) : "");
  }
}

void MotionNode::answer(const msg::PlanRequest& request) {
  auto log = logging::get("motion");
  status_.set_state(msg::kStateBusy);
  const motion::Joints start = dds::to_joints(request.start_rad());
  std::vector<motion::ViewGoal> goals;
  for (const auto& g : request.goals()) {
    auto pose = dds::to_pose(g.T_world_sensor());
    if (!pose) {
      reply_status(request, msg::kPlanBadRequest, "goal pose: " + pose.error().describe());
      return;
    }
    goals.push_back({*pose, g.roll_free()});
  }
  motion::Plan plan;
  {
    auto timer = status_.time("plan");
    // The request's budget caps the planner's own (a second-choice request may get less).
    switch (request.mode()) {
      case msg::kPlanToViews: plan = planner_.plan_to_views(start, goals, request.time_budget_s()); break;
      case msg::kPlanExplore:
      case msg::kPlanExploreForViews:
        plan = planner_.plan_exploration(start, goals, request.time_budget_s(), *dds::explore_weights_of(request.mode()));
        break;
      case msg::kPlanSweep: plan = planner_.plan_sweep(start, std::numbers::pi); break;
    }
  }
  // A swept sensor scans by turning joint 6 from where the arm stops: a motion to a place the
  // turn could not start from would only end in a refused scan.
  if (plan.status == motion::PlanStatus::kOk && request.mode() != msg::kPlanSweep && !plan.path.empty() &&
      !planner_.sweep_possible(plan.path.back())) {
    plan.status = motion::PlanStatus::kGoalsUnknown;
    plan.reason = "the swept sensor's turn from the goal does not pass (joint 6's limits or not known free): " + plan.reason;
    plan.path.clear();
  }
  msg::PlanResult result;
  result.header(dds::make_header(settings_.run_id, request.header().scan_sequence(), "world"));
  result.request_id(request.request_id());
  result.status(dds::to_msg(plan.status));
  result.reason(plan.reason.substr(0, 255));
  result.map_version(plan.map_version != 0 ? plan.map_version : replica_.version());
  result.planning_time_s(plan.seconds);
  result.work_s(plan.work_s);
  result.chosen_goal_index(plan.status == motion::PlanStatus::kOk && !plan.exploration && request.mode() != msg::kPlanSweep
                               ? static_cast<std::int32_t>(plan.view_index)
                               : -1);
  for (std::size_t i = 0; i < request.goals().size() && i < msg::kMaxPlanGoals; ++i) {
    msg::GoalResult g;
    g.failure(msg::kGoalNotTried);
    for (const auto& c : plan.candidates) {
      if (c.view_index == i) {
        g.failure(goal_failure(c.status));
        g.reason(c.reason.substr(0, 127));
      }
    }
    result.goal_results().push_back(g);
  }
  double motion_s = 0.0;  // how long the arm will take: time for work the next iteration needs
  if (plan.status == motion::PlanStatus::kOk) {
    const auto trajectory = motion::time_parametrize(plan.path, arm_.limits(), settings_.speed_scale);
    if (!trajectory.time_from_start_s.empty()) motion_s = trajectory.time_from_start_s.back();
    if (trajectory.positions_rad.size() > msg::kMaxTrajectoryPoints) {
      reply_status(request, msg::kPlanFailed, "path has more points than a trajectory message holds");
      return;
    }
    for (std::size_t k = 0; k < trajectory.positions_rad.size(); ++k) {
      msg::TrajectoryPoint p;
      p.positions_rad(dds::to_array(trajectory.positions_rad[k]));
      p.time_from_start_s(trajectory.time_from_start_s[k]);
      result.trajectory().push_back(p);
    }
    result.goal_T_world_sensor(dds::to_msg(arm_.forward(plan.path.back())));
    log->info("request {}: {} in {:.3f} s{}, {} waypoints, {:.2f} rad{}", request.request_id(),
              plan.exploration ? "exploration view" : plan.reason, plan.seconds, work_note(plan.work_s),
              plan.path.size(), plan.length_rad,
              plan.exploration ? fmt::format(", gain {:.1f} ({} unknown items); {}", plan.gain, plan.gain_items, plan.reason)
                               : tally_failures(plan.candidates, "; the views before it: "));
  } else {
    log->info("request {}: {} after {:.3f} s{}, {} candidates: {}{}", request.request_id(), motion::to_string(plan.status),
              plan.seconds, work_note(plan.work_s), request.goals().size(), plan.reason, tally_failures(plan.candidates, "; "));
    // The reply's reasons are cut to fit the message: the log keeps the first candidates' whole.
    for (std::size_t c = 0; c < plan.candidates.size() && c < 3; ++c)
      log->info("  view {}: {}", plan.candidates[c].view_index, plan.candidates[c].reason);
  }
  // An iteration's first view request holds its best views; a second (views near the sensor) adds
  // its own. Those of requests that led to no motion give way to newer ones.
  if (request.mode() == msg::kPlanToViews) {
    unreached_goals_.insert(unreached_goals_.end(), plan.unreached_goals.begin(), plan.unreached_goals.end());
    const std::size_t keep = 2 * settings_.planner.unreached_views * settings_.planner.unreached_goals_per_view;
    if (unreached_goals_.size() > keep)
      unreached_goals_.erase(unreached_goals_.begin(), unreached_goals_.end() - static_cast<std::ptrdiff_t>(keep));
  }
  if (auto ok = results_.write(result); !ok)
    logging::get("motion")->error("request {}: the plan was not sent: {}", request.request_id(), ok.error().describe());
  status_.count_processed();
  // A sweep's turn is timed by the scanner's line rate, not by this planner: nothing to prepare.
  if (plan.status == motion::PlanStatus::kOk && request.mode() != msg::kPlanSweep) work_while_moving(request.request_id(), plan, motion_s);
  status_.set_state(msg::kStateReady);
}

}  // namespace vantage::motion_node
