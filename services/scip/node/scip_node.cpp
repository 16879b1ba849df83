#include "scip_node.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <numbers>

#include "vantage/dds/convert.hpp"
#include "vantage/dds/status_names.hpp"
#include "vantage/logging/log.hpp"

namespace vantage::scip::node {
namespace {

// Our plan and trajectory request ids sit far above the coordinator's (which count from 1):
// the motion service and the arm answer by id, and both requesters read every answer.
constexpr std::uint64_t kIdBase = 1ull << 40;
constexpr std::size_t kMaxKeptReplies = 16;  // per reply table (plan_results_, motion_results_)

double sys_s() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

}  // namespace

ScipNode::ScipNode(dds::Participant& participant, Driver& driver, const kinematics::ArmModel& arm,
                   const sensor_model::SensorSpec& image_spec, const NodeSettings& settings)
    : driver_(driver),
      arm_(arm),
      image_spec_(image_spec),
      settings_(settings),
      requests_(participant.reader(dds::topics::kScanRequest)),
      joints_(participant.reader(dds::topics::kJointState)),
      plans_(participant.reader(dds::topics::kPlanResult)),
      motions_(participant.reader(dds::topics::kMotionResult)),
      plan_requests_(participant.writer(dds::topics::kPlanRequest)),
      trajectories_(participant.writer(dds::topics::kTrajectory)),
      images_(participant.writer(dds::topics::kRangeImage)),
      loop_(participant),
      status_(participant, std::string(dds::status_names::kSensor), settings.run_id) {
  status_.watch(requests_);
  status_.watch(joints_);
  status_.watch_output(plan_requests_);
  status_.watch_output(trajectories_);
  status_.watch_output(images_);
  status_.attach(loop_);
  loop_.on(requests_, [this](msg::ScanRequest m) { on_request(m); });
  loop_.on(joints_, [this](msg::JointState m) {
    const kinematics::Joints q = dds::to_joints(m.positions_rad());
    std::lock_guard lock(mutex_);
    history_.add(static_cast<double>(m.header().stamp_ns()) * 1e-9, q);
    history_.prune_before(sys_s() - 120.0);
    latest_q_ = q;
    latest_q_at_ = sys_s();
  });
  loop_.on(plans_, [this](msg::PlanResult m) {
    if (m.request_id() < kIdBase) return;
    std::lock_guard lock(mutex_);
    plan_results_[m.request_id()] = std::move(m);
    // One request is awaited at a time: late or made-up replies are kept at most kMaxKeptReplies
    // (the oldest ids dropped; docs/bounds.md).
    while (plan_results_.size() > kMaxKeptReplies) plan_results_.erase(plan_results_.begin());
    cv_.notify_all();
  });
  loop_.on(motions_, [this](msg::MotionResult m) {
    if (m.request_id() < kIdBase) return;
    std::lock_guard lock(mutex_);
    motion_results_[m.request_id()] = std::move(m);
    while (motion_results_.size() > kMaxKeptReplies) motion_results_.erase(motion_results_.begin());
    cv_.notify_all();
  });
  auto axis = sweep_axis(arm_);
  if (!axis) throw ConfigError("the robot's sensor mount: " + axis.error().message);
  axis_ = *axis;
  status_.set_state(msg::kStateStarting, "connecting to " + driver_.address().text);
  worker_ = std::thread([this] { worker(); });
}

ScipNode::~ScipNode() {
  stopping_ = true;
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void ScipNode::run() {
  loop_.run();
  stopping_ = true;
  cv_.notify_all();
}

void ScipNode::on_request(const msg::ScanRequest& m) {
  auto log = logging::get("sensor");
  if (m.request_id() == 0 || m.header().scan_sequence() == 0) {
    log->warn("scan request {} (sequence {}) dropped: ids start at 1", m.request_id(), m.header().scan_sequence());
    return;
  }
  const std::string run_id = m.header().run_id().to_string();
  Request r{m.request_id(), m.header().scan_sequence(), run_id.empty() ? settings_.run_id : run_id};
  std::lock_guard lock(mutex_);
  if (auto it = answered_.find(r.sequence); it != answered_.end()) {
    // The coordinator asked again (its wait ran out): the same sweep, never a second one.
    msg::RangeImage again = it->second;
    again.request_id(r.request_id);
    if (auto ok = images_.write(again); !ok) log->error("scan {}: the sweep asked again was not sent: {}", r.sequence, ok.error().describe());
    log->info("scan {} asked again (request {}): sent the sweep already taken", r.sequence, r.request_id);
    return;
  }
  if (busy_sequence_ == r.sequence) {
    log->info("scan {} asked again (request {}) while its sweep runs: answered when done", r.sequence, r.request_id);
    pending_ = r;  // the newest request id gets the image
    return;
  }
  pending_ = r;
  cv_.notify_all();
}

bool ScipNode::ensure_connected() {
  auto log = logging::get("sensor");
  while (!stopping_) {
    if (driver_.is_open() && geometry_) return true;
    auto info = driver_.connect();
    if (info) {
      auto g = sweep_geometry(info->params, image_spec_, axis_, settings_.sweep.lines);
      if (!g) {
        log->error("{}: {}", driver_.address().text, g.error().message);
        status_.set_state(msg::kStateDegraded, g.error().message.substr(0, 250));
        driver_.close();
      } else {
        geometry_ = *g;
        const double period = info->params.line_period_s();
        log->info("{}: {} ({}), PP: steps {}..{} front {} of {} per turn, {}-{} mm, {} rpm; {} sweep: steps {}..{} -> {}x{} image, {} lines = {:.1f} s",
                  driver_.address().text, info->params.model, info->version.contains("FIRM") ? info->version.at("FIRM") : "?",
                  info->params.amin, info->params.amax, info->params.afrt, info->params.ares, info->params.dmin_mm,
                  info->params.dmax_mm, info->params.scan_rpm, axis_.kind == SweepKind::kNodding ? "nodding" : "propeller",
                  g->start_step, g->end_step, g->spec.width, g->spec.height, settings_.sweep.lines, settings_.sweep.lines * period);
        status_.set_state(msg::kStateReady);
        return true;
      }
    } else {
      log->error("{}", info.error().message);
      status_.set_state(msg::kStateDegraded, info.error().message.substr(0, 250));
    }
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, std::chrono::duration<double>(settings_.reconnect_period_s), [this] { return stopping_.load(); });
  }
  return false;
}

Expected<void> ScipNode::send_and_wait(msg::JointTrajectory traj, double timeout_s) {
  const std::uint64_t id = traj.request_id();
  if (auto ok = trajectories_.write(traj); !ok) return std::unexpected(ok.error());
  std::unique_lock lock(mutex_);
  if (!cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return motion_results_.contains(id) || stopping_; })) {
    return fail(ErrorCode::kTimeout, fmt::format("the arm did not finish its move within {:.0f} s", timeout_s));
  }
  if (stopping_) return fail(ErrorCode::kFailed, "stopping");
  const msg::MotionResult r = motion_results_.at(id);
  if (r.outcome() != msg::kMotionReached) return fail(ErrorCode::kFailed, "the arm's move failed: " + r.reason().to_string());
  return {};
}

Expected<void> ScipNode::return_to_view(const Request& r) {
  if (!view_q_) return {};
  kinematics::Joints q;
  {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_for(lock, std::chrono::seconds(5), [&] { return latest_q_ && sys_s() - latest_q_at_ < 1.0; })) {
      return fail(ErrorCode::kTimeout, "no recent joint state from the arm");
    }
    q = *latest_q_;
  }
  const double d6 = std::abs(q[5] - (*view_q_)[5]);
  if (d6 < 1e-3) return {};
  // Joint 6 alone, back through the turn the motion service checked.
  msg::JointTrajectory back;
  back.header(dds::make_header(r.run_id, r.sequence, "world"));
  back.request_id(kIdBase + ++next_id_);
  back.plan_request_id(plan_id_);
  kinematics::Joints end = q;
  end[5] = (*view_q_)[5];
  msg::TrajectoryPoint a, b;
  a.positions_rad(dds::to_array(q));
  a.time_from_start_s(0.0);
  b.positions_rad(dds::to_array(end));
  b.time_from_start_s(std::max(0.5, d6 / 0.5));
  back.points().push_back(a);
  back.points().push_back(b);
  return send_and_wait(back, b.time_from_start_s() + 15.0);
}

Expected<void> ScipNode::prepare_turn(const Request& r, int attempt) {
  kinematics::Joints q;
  {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_for(lock, std::chrono::seconds(5), [&] { return latest_q_ && sys_s() - latest_q_at_ < 1.0; })) {
      return fail(ErrorCode::kTimeout, "no recent joint state from the arm");
    }
    q = *latest_q_;
  }
  if (attempt == 1) {
    view_q_ = q;
  } else {
    // A retry starts from the view again, wherever the last attempt left the arm.
    if (auto ok = return_to_view(r); !ok) return ok;
    q = *view_q_;
  }
  // The turn is checked by the motion service against the map before the arm moves.
  plan_id_ = kIdBase + ++next_id_;
  msg::PlanRequest pr;
  pr.header(dds::make_header(r.run_id, r.sequence, "world"));
  pr.request_id(plan_id_);
  pr.start_rad(dds::to_array(q));
  pr.mode(msg::kPlanSweep);
  pr.map_version(0);  // the map the motion service holds: it has integrated every earlier scan
  pr.time_budget_s(1.0);
  if (auto ok = plan_requests_.write(pr); !ok) return std::unexpected(ok.error());
  msg::PlanResult plan;
  {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_for(lock, std::chrono::duration<double>(settings_.plan_timeout_s), [&] { return plan_results_.contains(plan_id_) || stopping_; })) {
      return fail(ErrorCode::kTimeout, fmt::format("the motion service did not answer the sweep check within {:.0f} s", settings_.plan_timeout_s));
    }
    if (stopping_) return fail(ErrorCode::kFailed, "stopping");
    plan = plan_results_.at(plan_id_);
    plan_results_.erase(plan_id_);
  }
  if (plan.status() != msg::kPlanOk || plan.trajectory().size() < 2) {
    return fail(ErrorCode::kFailed, "the motion service refused the sweep: " + plan.reason().to_string());
  }
  plan_reason_ = plan.reason().to_string();
  // A nodding sweep first goes to one side of the cone (its own timing, fast), then scans across:
  // the scan starts where joint 6 turns back.
  const auto& pts = plan.trajectory();
  std::size_t turn = 0;
  for (std::size_t k = 1; k + 1 < pts.size(); ++k) {
    const double a = pts[k].positions_rad()[5] - pts[k - 1].positions_rad()[5];
    const double b = pts[k + 1].positions_rad()[5] - pts[k].positions_rad()[5];
    if (a * b < 0) {
      turn = k;
      break;
    }
  }
  scan_points_.assign(pts.begin() + static_cast<std::ptrdiff_t>(turn), pts.end());
  if (turn > 0) {
    msg::JointTrajectory pre;
    pre.header(dds::make_header(r.run_id, r.sequence, "world"));
    pre.request_id(kIdBase + ++next_id_);
    pre.plan_request_id(plan_id_);
    const double t0 = pts.front().time_from_start_s();
    for (std::size_t k = 0; k <= turn; ++k) {
      msg::TrajectoryPoint p = pts[k];
      p.time_from_start_s(p.time_from_start_s() - t0);
      if (k == turn) p.velocities_rad_s(std::array<double, 6>{});
      pre.points().push_back(p);
    }
    const double move_s = pre.points().back().time_from_start_s();
    if (auto ok = send_and_wait(pre, move_s + 15.0); !ok) return ok;
    logging::get("sensor")->info("scan {} attempt {}: at the sweep's start ({:.2f} s)", r.sequence, attempt, move_s);
  }
  return {};
}

Expected<void> ScipNode::start_turn(const Request& r, int attempt) {
  auto log = logging::get("sensor");
  // Timed so that neighbouring lines are one line spacing apart: `lines` across the cone
  // (nodding) or over the half turn (propeller).
  const double period = driver_.info().params.line_period_s();
  const double spacing = (axis_.kind == SweepKind::kNodding ? geometry_->spec.fov_rad : std::numbers::pi) / settings_.sweep.lines;
  const double omega = spacing / period;
  const auto& pts = scan_points_;
  const double q6_0 = pts.front().positions_rad()[5];
  const double total = std::abs(pts.back().positions_rad()[5] - q6_0);
  const double duration = total / omega;
  const double signed_omega = pts.back().positions_rad()[5] >= q6_0 ? omega : -omega;
  msg::JointTrajectory traj;
  traj.header(dds::make_header(r.run_id, r.sequence, "world"));
  const std::uint64_t turn_id = kIdBase + ++next_id_;
  traj.request_id(turn_id);
  traj.plan_request_id(plan_id_);
  for (std::size_t k = 0; k < pts.size(); ++k) {
    msg::TrajectoryPoint p = pts[k];
    p.time_from_start_s(duration * std::abs(p.positions_rad()[5] - q6_0) / total);
    std::array<double, 6> v{};
    if (k > 0 && k + 1 < pts.size()) v[5] = signed_omega;
    p.velocities_rad_s(v);
    traj.points().push_back(p);
  }
  {
    std::lock_guard lock(mutex_);
    turn_id_ = turn_id;
  }
  if (auto ok = trajectories_.write(traj); !ok) return std::unexpected(ok.error());
  log->info("scan {} attempt {}: {} ({:.3f} rad/s, {:.1f} s)", r.sequence, attempt, plan_reason_, signed_omega, duration);
  return {};
}

void ScipNode::publish(const Request& r, const sensor_model::RangeImage& image) {
  auto m = dds::to_msg(image, r.run_id, "sensor", r.request_id);
  if (!m) {
    logging::get("sensor")->error("scan {}: {}", r.sequence, m.error().message);
    return;
  }
  m->header().stamp_ns(static_cast<std::uint64_t>(image.stamp_s * 1e9));
  {
    std::lock_guard lock(mutex_);
    answered_[r.sequence] = *m;
    while (answered_.size() > 4) answered_.erase(answered_.begin());
    if (pending_ && pending_->sequence == r.sequence) m->request_id(pending_->request_id), pending_.reset();
  }
  if (auto ok = images_.write(*m); !ok) logging::get("sensor")->error("scan {}: {}", r.sequence, ok.error().message);
  ++published_;
}

void ScipNode::worker() {
  auto log = logging::get("sensor");
  while (!stopping_) {
    if (!ensure_connected()) return;
    Request r;
    {
      std::unique_lock lock(mutex_);
      cv_.wait_for(lock, std::chrono::milliseconds(200), [this] { return pending_.has_value() || stopping_; });
      if (stopping_) return;
      if (!pending_) continue;
      r = *pending_;
      pending_.reset();
      busy_sequence_ = r.sequence;
    }
    status_.set_state(msg::kStateBusy, fmt::format("sweep for scan {}", r.sequence));
    SweepMotion motion;
    motion.prepare = [&](int attempt) { return prepare_turn(r, attempt); };
    motion.start = [&](int attempt) { return start_turn(r, attempt); };
    motion.done = [&](double) {
      std::lock_guard lock(mutex_);
      return motion_results_.contains(turn_id_);
    };
    motion.joints = [&]() -> const JointHistory& {
      std::lock_guard lock(mutex_);
      history_copy_ = history_;
      return history_copy_;
    };
    motion.max_duration = std::chrono::milliseconds(static_cast<long>((1.2 * settings_.sweep.lines * driver_.info().params.line_period_s() + 15.0) * 1e3));
    const auto t0 = std::chrono::steady_clock::now();
    SweepReport report;
    auto image = run_sweep(driver_, arm_, *geometry_, settings_.sweep, r.sequence, motion, settings_.attempts, &report);
    // The arm goes back to the view it was asked to scan from: the coordinator plans its next
    // motion from there.
    if (auto back = return_to_view(r); !back) log->error("scan {}: back to the view: {}", r.sequence, back.error().message);
    view_q_.reset();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& st = driver_.stats();
    if (image) {
      status_.record("scan", seconds);
      publish(r, *image);
      log->info("scan {} (request {}): {} lines in {:.1f} s -> {}x{} image, {} valid pixels; attempt {}; link: {} lines, {} bad sums, {} missing, {} garbage bytes, {} reconnects, clock drift {:.0f} ppm",
                r.sequence, r.request_id, report.stats.lines_used, report.duration_s, image->spec.width, image->spec.height,
                report.stats.pixels_valid, report.attempts, st.lines, st.lines_bad_sum, st.lines_missing, st.garbage_bytes,
                st.connects > 0 ? st.connects - 1 : 0, driver_.clock().drift_ppm());
      status_.set_state(msg::kStateReady);
    } else {
      // Nothing partial goes out: the coordinator's request times out and it asks again.
      log->error("scan {} (request {}) given up: {}", r.sequence, r.request_id, image.error().message);
      for (std::size_t i = 0; i < report.failures.size(); ++i) log->error("  attempt {}: {}", i + 1, report.failures[i]);
      status_.set_state(msg::kStateDegraded, image.error().message.substr(0, 250));
    }
    std::lock_guard lock(mutex_);
    busy_sequence_.reset();
  }
}

}  // namespace vantage::scip::node
