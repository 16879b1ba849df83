// RobotCollisionModel: sphere cover, self-collision, displacement bound.
#include <gtest/gtest.h>

#include "test_util.hpp"
#include "vantage/kinematics/collision_model.hpp"

namespace vantage::kinematics {
namespace {
TEST(Placeholder, Builds) { SUCCEED(); }
}  // namespace
}  // namespace vantage::kinematics
