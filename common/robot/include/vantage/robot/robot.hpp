#pragma once
// The arm a scene describes, built once for every process that needs it (the simulated arm,
// the sensor simulator's robot meshes, mapping's self-filter, motion planning, the coordinator's
// path lengths). Reads only the scene's SceneSetup: no ground truth.

#include "vantage/kinematics/arm_model.hpp"
#include "vantage/scene/scene.hpp"

namespace vantage::robot {

/// The arm of `setup` (URDF or built-in, base pose, sensor mount). Throws ConfigError naming the
/// scene file when the robot cannot be built.
kinematics::ArmModel make_arm(const scene::RobotSetup& setup, const std::filesystem::path& scene_file = {});

/// The scene's initial joints as the kinematics type.
kinematics::Joints initial_joints(const scene::RobotSetup& setup);

}  // namespace vantage::robot
