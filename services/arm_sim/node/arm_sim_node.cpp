#include "arm_sim_node.hpp"

#include <fmt/format.h>

#include "convert.hpp"
#include "vantage/dds/convert.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/logging/log.hpp"

namespace vantage::arm_sim::node {

ArmSimNode::ArmSimNode(dds::Participant& participant, ArmSimulator& sim, const NodeSettings& settings)
    : sim_(sim),
      settings_(settings),
      trajectories_(participant.reader(dds::topics::kTrajectory)),
      joint_state_(participant.writer(dds::topics::kJointState)),
      true_state_(participant.writer(dds::topics::kTrueJointState)),
      results_(participant.writer(dds::topics::kMotionResult)),
      loop_(participant),
      status_(participant, std::string(dds::status_names::kArm), settings.run_id),
      last_tick_(std::chrono::steady_clock::now()) {
  status_.watch(trajectories_);
  status_.watch_output(joint_state_);
  status_.watch_output(true_state_);
  status_.watch_output(results_);
  status_.attach(loop_);
  loop_.on(trajectories_, [this](msg::JointTrajectory m) { on_trajectory(m); });
  loop_.every(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(settings_.state_period_s)),
              [this] { tick(); }, "state");
  publish_state();
  persist(true);
  status_.set_state(msg::kStateReady);
}

void ArmSimNode::run() { loop_.run(); }

void ArmSimNode::persist(bool force) {
  if (settings_.state_file.empty()) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_persist_ < std::chrono::milliseconds(50)) return;
  last_persist_ = now;
  ArmState state;
  state.true_rad = sim_.true_joints();
  if (current_) {
    state.trajectory_id = current_->request_id;
    state.run_id = current_->run_id;
  }
  if (auto ok = save_arm_state(settings_.state_file, state); !ok) {
    logging::get("arm")->error("{}; a restart would lose the arm's pose", ok.error().describe());
    settings_.state_file.clear();
  }
}

// The process that died was executing this trajectory: its requester waits for a result. The arm
// stopped where the state file says (at most 50 ms of motion before the kill); the answer says so,
// once a reader has had a second to match (a result written before it matches is lost to it).
void ArmSimNode::answer_interrupted() {
  if (settings_.interrupted_trajectory == 0) return;
  const auto now = std::chrono::steady_clock::now();
  if (results_.matched() == 0) return;
  if (results_matched_at_ == std::chrono::steady_clock::time_point{}) results_matched_at_ = now;
  if (now - results_matched_at_ < std::chrono::seconds(1)) return;
  MotionReport r;
  r.outcome = MotionOutcome::kRejected;
  r.reason = "interrupted: vantage_arm_sim was started again during this trajectory; the arm stopped where it was";
  r.final_true_rad = sim_.true_joints();
  logging::get("arm")->warn("trajectory {}: {}", settings_.interrupted_trajectory, r.reason);
  reply(settings_.interrupted_trajectory, settings_.interrupted_run_id, r);
  settings_.interrupted_trajectory = 0;
}

void ArmSimNode::on_trajectory(const msg::JointTrajectory& m) {
  auto log = logging::get("arm");
  auto req = from_msg(m);
  const std::string run_id = m.header().run_id().to_string();
  if (!req) {
    log->warn("trajectory {} rejected: {}", m.request_id(), req.error().message);
    MotionReport r;
    r.outcome = MotionOutcome::kRejected;
    r.reason = req.error().message;
    r.final_true_rad = sim_.true_joints();
    reply(m.request_id(), run_id, r);
    return;
  }
  if (current_) {
    MotionReport r;
    r.outcome = MotionOutcome::kRejected;
    r.reason = fmt::format("busy: executing trajectory {}", current_->request_id);
    r.final_true_rad = sim_.true_joints();
    reply(req->request_id, req->run_id, r);
    return;
  }
  if (auto rejected = sim_.start(req->trajectory)) {
    log->warn("trajectory {} rejected: {}", req->request_id, rejected->reason);
    reply(req->request_id, req->run_id, *rejected);
    publish_state();
    return;
  }
  log->info("trajectory {}: {} points, {:.2f} s", req->request_id, req->trajectory.points.size(),
            req->trajectory.points.back().time_from_start_s);
  current_ = Current{req->request_id, req->run_id.empty() ? settings_.run_id : req->run_id};
  persist(true);
  status_.set_state(msg::kStateBusy);
  last_tick_ = std::chrono::steady_clock::now();
  if (settings_.time_scale <= 0.0) {
    std::optional<MotionReport> r;
    {
      auto timer = status_.time("execute");
      while (!r) r = sim_.advance(1e9);
    }
    finish(*r);
  }
}

void ArmSimNode::tick() {
  const auto now = std::chrono::steady_clock::now();
  const double wall = std::chrono::duration<double>(now - last_tick_).count();
  last_tick_ = now;
  answer_interrupted();
  if (current_) {
    std::optional<MotionReport> r;
    {
      auto timer = status_.time("execute");
      r = sim_.advance(wall * settings_.time_scale);
    }
    if (r) {
      finish(*r);
      return;  // finish() published the state
    }
    persist(false);
  }
  publish_state();
}

void ArmSimNode::finish(const MotionReport& report) {
  auto log = logging::get("arm");
  const Current c = *current_;
  current_.reset();
  persist(true);
  ++motions_done_;
  status_.count_processed();
  if (report.outcome == MotionOutcome::kCollision) {
    log->error("trajectory {}: {} (stopped after {:.3f} s, {} checks)", c.request_id, report.reason, report.duration_s,
               report.checks);
    status_.set_state(msg::kStateDegraded, bounded(report.reason, 120));
  } else {
    log->info("trajectory {}: {} after {:.3f} s ({} collision checks, max step {:.2f} mm)", c.request_id,
              to_string(report.outcome), report.duration_s, report.checks, 1000.0 * report.max_check_step_m);
    status_.set_state(msg::kStateReady);
  }
  reply(c.request_id, c.run_id, report);
  // The coordinator takes the next scan's joints from the first state stamped after the result.
  publish_state();
}

void ArmSimNode::reply(std::uint64_t request_id, const std::string& run_id, const MotionReport& report) {
  const msg::MotionResult m =
      to_msg(dds::make_header(bounded(run_id.empty() ? settings_.run_id : run_id, 64), 0, "arm"), request_id, report,
             sim_.reported_joints());
  if (auto ok = results_.write(m); !ok) logging::get("arm")->error("motion result {}: {}", request_id, ok.error().message);
}

void ArmSimNode::publish_state() {
  const msg::Header h = dds::make_header(bounded(settings_.run_id, 64), 0, "arm");
  const Joints v = sim_.true_velocities();
  if (auto ok = joint_state_.write(dds::to_msg(h, sim_.reported_joints(), v)); !ok) {
    logging::get("arm")->warn("joint state: {}", ok.error().message);
  }
  if (auto ok = true_state_.write(dds::to_msg(h, sim_.true_joints(), v)); !ok) {
    logging::get("arm")->warn("true joint state: {}", ok.error().message);
  }
}

}  // namespace vantage::arm_sim::node
