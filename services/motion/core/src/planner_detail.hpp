#pragma once
// Helpers the planner's request steps share (private to motion_core).

#include <chrono>
#include <string>

#include "vantage/core/work_clock.hpp"
#include "vantage/motion/planner.hpp"

namespace vantage::motion::detail {

/// The settings' budget, capped by a request's own when it gives one (> 0).
double capped(double settings_s, double request_s);

/// A phase's time for the log: seconds, and in deterministic mode also the work charged for it
/// (what the budget's shares saw).
std::string phase_time(const WorkClock& clock, double real_s, double work_s);

}  // namespace vantage::motion::detail

namespace vantage::motion {

/// What a plan_to_views and a plan_exploration request share: the plan being made, its times on
/// both clocks, and where it starts.
class MotionPlanner::Request {
 protected:
  using Clock = std::chrono::steady_clock;
  explicit Request(MotionPlanner& p) : p_(p), t0_(Clock::now()), w0_(p.clock_.now()) {
    plan_.map_version = p.checker_.map().version();
  }
  // entry_ and start_ from the measured start (see resolve_start); false when it is invalid,
  // the plan then saying why.
  bool resolve(const Joints& measured) {
    const auto resolved = p_.resolve_start(measured);
    if (!resolved) {
      plan_.status = PlanStatus::kStartInvalid;
      plan_.reason = resolved.error().message;
      return false;
    }
    entry_ = resolved->entry;
    start_ = resolved->from;
    return true;
  }
  Plan& done() {
    plan_.seconds = std::chrono::duration<double>(Clock::now() - t0_).count();
    plan_.work_s = std::chrono::duration<double>(p_.clock_.now() - w0_).count();
    return plan_;
  }

  MotionPlanner& p_;
  const Clock::time_point t0_, w0_;
  Plan plan_;
  Joints entry_, start_;
};

}  // namespace vantage::motion
