// Built-in arms, defined as URDF text so that they take exactly the same code path as a file.

#include <string_view>

#include "arm_model_impl.hpp"

namespace vantage::kinematics::detail {

namespace {

// "large_6r": a KUKA KR16-like ortho-parallel arm (Brandstoetter et al. 2014, Table 1 values for the
// KR16: a1 = 0.26, a2 = -0.035, b = 0, c1 = 0.675, c2 = 0.68, c3 = 0.67, c4 = 0.158 m), reach about
// 1.6 m from axis 1. Joint angles are the paper's (zero = arm straight up). Links are boxes and
// cylinders sized like the real arm's housings, so the sensor can go under a 0.45 m chair seat.
constexpr std::string_view kLarge6r = R"URDF(<?xml version="1.0"?>
<robot name="large_6r">
  <link name="base_link">
    <collision><origin xyz="0 0 0.2" rpy="0 0 0"/><geometry><cylinder radius="0.2" length="0.4"/></geometry></collision>
  </link>
  <link name="link_1">
    <collision><origin xyz="0.1 0 0.15" rpy="0 0 0"/><geometry><box size="0.5 0.36 0.3"/></geometry></collision>
  </link>
  <link name="link_2">
    <collision><origin xyz="0 0 0.34" rpy="0 0 0"/><geometry><box size="0.18 0.22 0.86"/></geometry></collision>
  </link>
  <link name="link_3">
    <collision><origin xyz="-0.035 0 0.1" rpy="0 0 0"/><geometry><box size="0.2 0.2 0.36"/></geometry></collision>
  </link>
  <link name="link_4">
    <collision><origin xyz="0 0 0.16" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.36"/></geometry></collision>
  </link>
  <link name="link_5">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.1 0.14 0.16"/></geometry></collision>
  </link>
  <link name="link_6">
    <collision><origin xyz="0 0 -0.015" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry></collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/><child link="link_1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="0" velocity="2.7"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/><child link="link_2"/>
    <origin xyz="0.26 0 0.275" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="2.5" effort="0" velocity="2.7"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/><child link="link_3"/>
    <origin xyz="0 0 0.68" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="0" velocity="2.7"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/><child link="link_4"/>
    <origin xyz="-0.035 0 0.25" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.1" upper="6.1" effort="0" velocity="5.8"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/><child link="link_5"/>
    <origin xyz="0 0 0.42" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="2.18" effort="0" velocity="5.8"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/><child link="link_6"/>
    <origin xyz="0 0 0.158" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.1" upper="6.1" effort="0" velocity="11.0"/>
  </joint>
</robot>
)URDF";

}  // namespace

std::string_view builtin_urdf(std::string_view name) {
  if (name == "large_6r") return kLarge6r;
  return {};
}

}  // namespace vantage::kinematics::detail
