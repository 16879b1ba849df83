#include "vantage/kinematics/collision_model.hpp"
#include "vantage/mapping/mapping_core.hpp"

namespace vantage::mapping {

StartSeed start_seed(const kinematics::RobotCollisionModel& robot, const kinematics::Joints& q,
                     const MappingSettings& settings, double voxel_m) {
  StartSeed out;
  // The arm beyond the column (frames 2 .. 6 and the sensor) gets room for its first motions.
  std::vector<kinematics::Sphere> at;
  robot.spheres(q, at);
  const auto link = robot.link_spheres();
  for (std::size_t i = 0; i < at.size(); ++i)
    if (link[i].frame >= 2) out.extra.push_back({at[i].center_m, at[i].radius_m + settings.seed_arm_padding_m});
  if (settings.seed_base_sweep)
    for (const auto& s : robot.base_sweep(q, voxel_m)) out.extra.push_back({s.center_m, s.radius_m + settings.base_sweep_padding_m});
  // Nothing below the mounting surface (the base link's xy plane) is free; a voxel's clearance.
  const geometry::Pose& T_base = robot.arm().T_world_base();
  const Eigen::Vector3d up = T_base.linear().col(2);
  out.above = map::ScanIntegrator::HalfSpace{T_base.translation() + up * voxel_m, up};
  return out;
}

}  // namespace vantage::mapping
