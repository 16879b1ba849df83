#include "vantage/robot/robot.hpp"

#include <fmt/format.h>

namespace vantage::robot {

kinematics::ArmModel make_arm(const scene::RobotSetup& setup, const std::filesystem::path& scene_file) {
  std::optional<kinematics::SensorMount> mount;
  if (setup.T_flange_sensor) {
    mount = kinematics::SensorMount{};
    mount->T_flange_sensor = *setup.T_flange_sensor;
  }
  try {
    if (setup.urdf) return kinematics::ArmModel::from_urdf(*setup.urdf, setup.T_world_base, mount);
    return kinematics::ArmModel::builtin(setup.builtin, setup.T_world_base, mount);
  } catch (const ConfigError& e) {
    if (scene_file.empty()) throw;
    throw ConfigError(fmt::format("{}: robot: {}", scene_file.string(), e.what()));
  }
}

kinematics::Joints initial_joints(const scene::RobotSetup& setup) {
  kinematics::Joints q;
  for (int i = 0; i < 6; ++i) q[i] = setup.initial_joints_rad[static_cast<std::size_t>(i)];
  return q;
}

}  // namespace vantage::robot
