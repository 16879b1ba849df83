#include "vantage/robot/robot.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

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

kinematics::Joints parse_joints_deg(const std::string& text, std::string_view flag) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    std::size_t used = 0;
    double x = 0.0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || item.find_first_not_of(" \t", used) != std::string::npos || !std::isfinite(x))
      throw ConfigError(fmt::format("{}: '{}' is not a number", flag, item));
    v.push_back(x);
  }
  if (v.size() != 6) throw ConfigError(fmt::format("{}: expected 6 comma-separated angles, got {}", flag, v.size()));
  kinematics::Joints q;
  for (int i = 0; i < 6; ++i) q[i] = v[static_cast<std::size_t>(i)] * std::numbers::pi / 180.0;
  return q;
}

kinematics::Joints initial_joints(const scene::RobotSetup& setup) { return setup.initial_joints_rad; }

WorldCollision make_world_collision(const kinematics::ArmModel& arm, const scene::SceneWorld& world) {
  std::vector<geometry::TriangleMesh> meshes;
  std::vector<std::string> names;
  const auto add = [&](const scene::Body& b) {
    meshes.push_back(b.mesh_world);
    switch (b.kind) {
      case scene::BodyKind::kObject:
        names.push_back(b.name == "object" ? "the object" : fmt::format("the object '{}'", b.name));
        break;
      case scene::BodyKind::kSupport: names.push_back(fmt::format("support '{}'", b.name)); break;
      case scene::BodyKind::kObstacle: names.push_back(fmt::format("obstacle '{}'", b.name)); break;
    }
  };
  add(world.object);
  for (const auto& b : world.obstacles) add(b);
  return WorldCollision(arm, std::move(meshes), std::move(names));
}

Expected<void> check_start(const kinematics::ArmModel& arm, const WorldCollision& world, const kinematics::Joints& q) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  constexpr double kLimitToleranceRad = 1e-9;  // ArmModel::within_limits'
  const auto& limits = arm.limits();
  const auto& joints = arm.joint_names();
  std::vector<std::string> problems;
  for (int i = 0; i < kinematics::kNumJoints; ++i) {
    const std::string& name = joints[static_cast<std::size_t>(i)];
    if (!std::isfinite(q[i])) {
      problems.push_back(fmt::format("joint {} ({}) is not a number", i + 1, name));
    } else if (q[i] < limits.lower_rad[i] - kLimitToleranceRad || q[i] > limits.upper_rad[i] + kLimitToleranceRad) {
      problems.push_back(fmt::format("joint {} ({}) at {:.2f} deg is outside its limits [{:.2f}, {:.2f}] deg", i + 1, name,
                                     q[i] / kDeg, limits.lower_rad[i] / kDeg, limits.upper_rad[i] / kDeg));
    }
  }
  if (!problems.empty()) return fail(ErrorCode::kOutOfRange, fmt::format("{}", fmt::join(problems, "; ")));
  const auto contacts = world.contacts(q);
  for (const auto& c : contacts) {
    problems.push_back(c.obstacle >= 0 ? fmt::format("link {} touches {}", c.link, c.other)
                                       : fmt::format("link {} touches link {} (self collision)", c.link, c.other));
  }
  for (const auto& c : world.enclosed(q)) {
    const bool touching = std::any_of(contacts.begin(), contacts.end(),
                                      [&](const Contact& t) { return t.frame == c.frame && t.obstacle == c.obstacle; });
    if (!touching) problems.push_back(fmt::format("link {} is inside {}", c.link, c.other));
  }
  if (!problems.empty()) return fail(ErrorCode::kInvalidArgument, fmt::format("the arm starts in collision: {}", fmt::join(problems, "; ")));
  return {};
}

void check_scene_start(const scene::Scene& scene, const kinematics::ArmModel& arm) {
  const WorldCollision world = make_world_collision(arm, scene.world);
  if (auto ok = check_start(arm, world, initial_joints(scene.setup.robot)); !ok) {
    throw ConfigError(fmt::format("{}: robot.initial_joints_deg: {}", scene.setup.file.string(), ok.error().message));
  }
}

}  // namespace vantage::robot
