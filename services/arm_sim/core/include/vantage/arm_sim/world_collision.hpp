#pragma once
// The ground-truth collision check the simulated arm uses. It lives in common/robot, beside the
// start check that the launcher and the arm simulator share (robot::check_start).

#include "vantage/robot/world_collision.hpp"

namespace vantage::arm_sim {

using kinematics::Joints;
using robot::Contact;
using robot::WorldCollision;

}  // namespace vantage::arm_sim
