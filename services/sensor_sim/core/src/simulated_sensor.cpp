#include "vantage/sensor_sim/simulated_sensor.hpp"

namespace vantage::sensor_sim {

NoiseSettings noise_from(const scene::NoiseSetup& setup) {
  NoiseSettings n;
  n.enabled = setup.enabled;
  n.seed = setup.seed;
  n.clip_sigma = setup.clip_sigma;
  return n;
}

SimulatedSensor::SimulatedSensor(const scene::Scene& scene, kinematics::ArmModel arm)
    : SimulatedSensor(scene, std::move(arm), noise_from(scene.setup.sensor.noise)) {}

SimulatedSensor::SimulatedSensor(const scene::Scene& scene, kinematics::ArmModel arm, const NoiseSettings& noise)
    : arm_(std::move(arm)), scanner_(scene.setup.sensor.spec, noise) {
  auto add = [&](const geometry::TriangleMesh& m, const std::string& name) {
    auto id = scanner_.caster().add_static(m);
    if (!id) throw ConfigError(scene.setup.file.string() + ": " + name + ": " + id.error().message);
  };
  add(scene.world.object.mesh_world, "object");
  for (const auto& b : scene.world.obstacles) add(b.mesh_world, b.name);
  for (int f = 0; f < 7; ++f) {
    auto id = scanner_.caster().add_dynamic(arm_.shape(f).mesh);
    if (!id) throw ConfigError(scene.setup.file.string() + ": robot link " + std::to_string(f) + ": " + id.error().message);
    link_mesh_[static_cast<std::size_t>(f)] = *id;
  }
}

Expected<sensor_model::RangeImage> SimulatedSensor::scan(const kinematics::Joints& q_true,
                                                         const kinematics::Joints& q_reported, std::uint64_t sequence,
                                                         double stamp_s, ScanStats* stats) {
  if (!q_true.allFinite() || !q_reported.allFinite()) {
    return fail(ErrorCode::kInvalidArgument, "joint state has a non-finite value");
  }
  arm_.link_poses(q_true, poses_);
  std::array<DynamicPose, 7> dynamic;
  for (int f = 0; f < 7; ++f) dynamic[static_cast<std::size_t>(f)] = {link_mesh_[static_cast<std::size_t>(f)], poses_[static_cast<std::size_t>(f)]};
  ReportedState reported;
  reported.sequence = sequence;
  reported.stamp_s = stamp_s;
  reported.T_world_sensor = arm_.forward(q_reported);
  reported.joints_rad = q_reported;
  return scanner_.scan(poses_[kinematics::ArmModel::kSensorFrame], reported, dynamic, stats);
}

}  // namespace vantage::sensor_sim
