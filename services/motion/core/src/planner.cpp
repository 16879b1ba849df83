#include "vantage/motion/planner.hpp"

#include <ompl/util/RandomNumbers.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "ompl_adapter.hpp"
#include "planner_detail.hpp"

namespace vantage::motion {

namespace og = ompl::geometric;
using detail::config_free;

double path_length(std::span<const Joints> path) {
  double len = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).norm();
  return len;
}

JointTrajectory time_parametrize(std::span<const Joints> path, const kinematics::JointLimits& limits,
                                 double speed_scale) {
  JointTrajectory t;
  double time = 0.0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (i > 0) {
      double seg = 0.0;
      for (int j = 0; j < 6; ++j)
        seg = std::max(seg, std::abs(path[i][j] - path[i - 1][j]) / (speed_scale * limits.max_velocity_rad_s[j]));
      time += std::max(seg, 1e-3);  // times strictly increase even for a repeated point
    }
    t.positions_rad.push_back(path[i]);
    t.time_from_start_s.push_back(time);
  }
  return t;
}

namespace detail {

double capped(double settings_s, double request_s) { return request_s > 0.0 ? std::min(settings_s, request_s) : settings_s; }

std::string phase_time(const WorkClock& clock, double real_s, double work_s) {
  return clock.deterministic() ? fmt::format("{:.2f} s (work {:.2f})", real_s, work_s) : fmt::format("{:.2f} s", real_s);
}

}  // namespace detail

MotionPlanner::MotionPlanner(const kinematics::ArmModel& arm, const PlanningWorld& world, Roadmap& roadmap,
                             const sensor_model::SensorSpec& sensor, PlannerSettings settings)
    : arm_(arm), checker_(world), roadmap_(roadmap), clock_(roadmap.clock()), sensor_(sensor), settings_(settings),
      simplifier_(std::make_unique<Simplifier>(world, arm.limits())),
      rays_(std::make_unique<sensor_model::RayTable>(sensor)) {}

MotionPlanner::~MotionPlanner() = default;

bool MotionPlanner::path_is_free(std::span<const Joints> path) const {
  if (path.empty()) return false;
  clock_.charge(settings_.work.path_check_s, path.size() - 1);
  if (!config_free(checker_, path.front())) return false;
  for (std::size_t i = 1; i < path.size(); ++i) {
    // The map at the map's step, the links against each other at the finer self step (the coarse
    // self check motion_free would add is the same test, sampled more sparsely).
    if (checker_.check_motion(path[i - 1], path[i], nullptr).status != Status::kFree ||
        checker_.motion_self_collision_fine(path[i - 1], path[i]))
      return false;
    // The waypoints keep a clearance between the links (MapCheckerSettings::self_margin_m); the
    // start has none to keep: the arm is there.
    if (checker_.self_clearance_violated(path[i])) return false;
  }
  return true;
}

std::optional<std::vector<Joints>> MotionPlanner::finish_path(std::vector<Joints> path,
                                                             std::chrono::steady_clock::time_point deadline) const {
  // Drop repeated points (a goal equal to a node, a start equal to the goal).
  path.erase(std::unique(path.begin(), path.end(), [](const Joints& a, const Joints& b) { return (a - b).norm() < 1e-12; }),
             path.end());
  if (path.size() == 1) path.push_back(path.front());
  if (settings_.simplify && path.size() > 2) {
    og::PathGeometric p = detail::to_ompl(simplifier_->si, path);
    auto& ps = simplifier_->simplifier;
    const auto t0 = clock_.now();
    ps.reduceVertices(p);
    clock_.charge(settings_.work.shortcut_round_s);
    while (std::chrono::duration<double>(clock_.now() - t0).count() < settings_.simplify_time_s && clock_.now() < deadline) {
      const bool shorter = ps.shortcutPath(p, 20, 10);
      clock_.charge(settings_.work.shortcut_round_s);
      if (!shorter) break;
    }
    ps.collapseCloseVertices(p);
    std::vector<Joints> s = detail::from_ompl(p);
    // The endpoints must stay exact; the simplified path is accepted only if it checks free.
    if (s.size() >= 2 && (s.front() - path.front()).norm() < 1e-9 && (s.back() - path.back()).norm() < 1e-9 &&
        path_is_free(s))
      return s;
  }
  if (!path_is_free(path)) return std::nullopt;
  return path;
}

Expected<MotionPlanner::Start> MotionPlanner::resolve_start(const Joints& measured) const {
  if (!measured.allFinite()) return fail(ErrorCode::kInvalidArgument, "start configuration non-finite");
  // Encoder noise may put a joint that stopped at its limit a little beyond it: bring it within.
  const auto& lim = arm_.limits();
  const Joints entry = measured.cwiseMax(lim.lower_rad).cwiseMin(lim.upper_rad);
  if ((entry - measured).cwiseAbs().maxCoeff() > settings_.start_tolerance_rad)
    return fail(ErrorCode::kOutOfRange, "start configuration out of limits");
  if (config_free(checker_, entry)) return Start{entry, entry};
  // The arm stops where its encoders say, a little off the planned (known-free) goal: plan from
  // the nearest known-free roadmap node within the encoder tolerance, and move there first.
  std::optional<Joints> best;
  double best_d = settings_.start_tolerance_rad, nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < roadmap_.sample_count(); ++i) {
    if (roadmap_.sample_state(i) != SampleState::kNode) continue;
    const Joints& q = roadmap_.sample(i);
    const double d = (q - entry).cwiseAbs().maxCoeff();
    nearest = std::min(nearest, d);
    if (d <= best_d && config_free(checker_, q)) {
      best_d = d;
      best = q;
    }
  }
  if (best) return Start{entry, *best};
  const CheckResult r = checker_.check_config(entry, nullptr);
  return fail(ErrorCode::kFailed, fmt::format(
      "start configuration not in known free space (map: {}, blocker at ({:.3f} {:.3f} {:.3f}), self-collision: {}; "
      "nearest roadmap node {:.4f} rad away)",
      r.status == Status::kFree ? "free" : r.status == Status::kUnknown ? "unknown" : "occupied", r.blocker_point_m.x(),
      r.blocker_point_m.y(), r.blocker_point_m.z(), checker_.self_collision(entry) ? "yes" : "no", nearest));
}

std::vector<Joints> MotionPlanner::local_samples(const Joints& center, std::size_t count) {
  ompl::RNG rng(settings_.seed + static_cast<std::uint32_t>(++explore_round_));
  std::vector<Joints> local{center};
  const auto& lim = arm_.limits();
  const Joints& lever = checker_.robot().lever_arms_m();
  for (std::size_t i = 0; i < count; ++i) {
    // Link travel of a few centimetres to a few decimetres, spread over all joints or over the
    // wrist only (early on only small motions, mostly of the wrist, stay in known space).
    const double travel_m = settings_.local_travel_m / static_cast<double>(1u << (i % 4));
    const bool wrist_only = (i / 4) % 2 == 0;
    const int first = wrist_only ? 3 : 0;
    Joints q = center;
    for (int j = first; j < 6; ++j) {
      const double sigma = travel_m / (std::max(lever[j], 0.05) * std::sqrt(6.0 - first));
      q[j] = std::clamp(rng.gaussian(center[j], sigma), lim.lower_rad[j], lim.upper_rad[j]);
    }
    local.push_back(q);
  }
  return local;
}

std::size_t MotionPlanner::add_samples_until(std::span<const Joints> samples,
                                            std::chrono::steady_clock::time_point deadline, bool first_chunk_always) {
  // Small chunks: the cost per sample varies several-fold (how many of its neighbours' edges are
  // free to check), so a chunk sized by the slowest rate so far can still run long (README: run notes).
  constexpr std::size_t kChunk = 5;
  double per_sample_s = 0.0;  // measured on the chunks so far
  for (std::size_t i = 0; i < samples.size();) {
    std::size_t n = std::min(kChunk, samples.size() - i);
    if (!(i == 0 && first_chunk_always)) {
      const double left_s = std::chrono::duration<double>(deadline - clock_.now()).count();
      // No chunk that would end past the deadline: as many samples as the time left holds.
      if (per_sample_s > 0.0) n = std::min(n, static_cast<std::size_t>(std::max(0.0, left_s / per_sample_s)));
      if (left_s <= 0.0 || n == 0) return i;
    }
    const auto t = clock_.now();
    roadmap_.add_samples(samples.subspan(i, n));
    const double chunk_s = std::chrono::duration<double>(clock_.now() - t).count();
    per_sample_s = std::max(per_sample_s, chunk_s / static_cast<double>(n));
    i += n;
  }
  return samples.size();
}

ConnectStats MotionPlanner::connect_goals(const Joints& from, std::span<const Joints> goals,
                                         std::chrono::steady_clock::time_point deadline) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const auto w0 = clock_.now();
  ConnectStats stats;
  // A roadmap edge joins k nearest samples within max_edge_rad: a path's configurations a quarter
  // of that apart are each other's nearest where the path runs through a gap in the samples.
  const double spacing = 0.25 * roadmap_.settings().max_edge_rad;
  for (std::size_t i = 0; i < goals.size(); ++i) {
    const Joints& goal = goals[i];
    const double left = std::chrono::duration<double>(deadline - clock_.now()).count();
    if (left <= 0.02) break;
    if (checker_.config_status(goal) != Status::kFree) continue;  // the map changed since the request
    ++stats.tried;
    // An equal share of what is left for each goal still to try: one that has no way in must not
    // take the time of the others (README: run notes).
    const double share = std::max(0.02, left / static_cast<double>(goals.size() - i));
    const RrtResult rrt = rrt_connect(checker_, arm_.limits(), from, goal, share, false, clock_, settings_.work.rrt_iteration_s);
    if (!rrt.solved) continue;
    std::vector<Joints> dense;
    for (std::size_t k = 1; k < rrt.path.size(); ++k) {
      const Joints& a = rrt.path[k - 1];
      const Joints& b = rrt.path[k];
      const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing)));
      for (int j = 1; j <= steps; ++j) dense.push_back(a + (b - a) * (static_cast<double>(j) / steps));
    }
    roadmap_.add_samples(dense);
    stats.samples += dense.size();
    const Joints goals_one[] = {goal};
    if (roadmap_.query(from, goals_one)) ++stats.connected;  // the check takes milliseconds: past the deadline too
  }
  stats.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  stats.work_s = std::chrono::duration<double>(clock_.now() - w0).count();
  return stats;
}

bool MotionPlanner::prepare_exploration_from(const Joints& q, std::chrono::steady_clock::time_point deadline) {
  if (settings_.local_samples == 0) return true;
  const std::vector<Joints> local = local_samples(q, settings_.local_samples);
  // Cut short, what was added stays; the request from there densifies on its own.
  if (add_samples_until(local, deadline, false) < local.size()) return false;
  prepared_from_ = q;
  return true;
}

}  // namespace vantage::motion
