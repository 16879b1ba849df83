#include "vantage/evaluator/reachability.hpp"

#include <numbers>

#include "vantage/kinematics/collision_model.hpp"

namespace vantage::evaluator {

ReachabilityFn make_arm_reachability(const kinematics::ArmModel& arm, const scene::SceneWorld& world,
                                     const ReachabilitySettings& settings) {
  struct State {
    kinematics::ArmModel arm;
    kinematics::RobotCollisionModel collision;
    SurfaceDistance bodies;
    ReachabilitySettings settings;
    std::vector<kinematics::Sphere> spheres;
  };
  auto state = std::make_shared<State>(State{arm, kinematics::RobotCollisionModel(arm), SurfaceDistance(world.merged()),
                                             settings, {}});
  return [state](const geometry::Pose& T_world_sensor) {
    const int rolls = std::max(1, state->settings.rolls);
    for (int k = 0; k < rolls; ++k) {
      const double roll = 2.0 * std::numbers::pi * k / rolls;
      const geometry::Pose T = T_world_sensor * geometry::Pose(Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()));
      for (const auto& sol : state->arm.inverse(T)) {
        if (state->settings.check_self_collision && state->collision.self_collision(sol.q)) continue;
        if (state->settings.check_environment) {
          state->collision.spheres(sol.q, state->spheres);
          bool clear = true;
          for (const auto& s : state->spheres) {
            if (state->bodies.distance(s.center_m.cast<float>()) <= s.radius_m + state->settings.clearance_m) {
              clear = false;
              break;
            }
          }
          if (!clear) continue;
        }
        return true;
      }
    }
    return false;
  };
}

}  // namespace vantage::evaluator
