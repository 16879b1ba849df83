#pragma once
// A reachability test for the scannable mask: can the arm put the sensor at this pose (any roll
// about the viewing axis, since the cone is symmetric), within its joint limits, free of self
// collision and with every link clear of the ground-truth bodies? Simulation only (reads the world).

#include <memory>

#include "vantage/evaluator/evaluator.hpp"
#include "vantage/kinematics/arm_model.hpp"

namespace vantage::evaluator {

struct ReachabilitySettings {
  int rolls = 12;               ///< rolls tried about the viewing axis (evenly over 2 pi)
  double clearance_m = 0.0;     ///< extra distance the padded link spheres keep from every body
  bool check_self_collision = true;
  bool check_environment = true;  ///< link spheres vs. the scene's bodies (object included)
};

/// The callback keeps its own copies of the arm and the world; it is not thread-safe.
ReachabilityFn make_arm_reachability(const kinematics::ArmModel& arm, const scene::SceneWorld& world,
                                     const ReachabilitySettings& settings = {});

}  // namespace vantage::evaluator
