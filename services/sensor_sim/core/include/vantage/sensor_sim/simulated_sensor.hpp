#pragma once
// The scanner in its simulated world: the scene's ground-truth bodies as static meshes and the
// arm's links (posed by forward kinematics of the TRUE joints) as dynamic meshes, so a scan sees
// the object, the obstacles and the robot itself. The image is stamped with the REPORTED joints
// and their forward kinematics, as the real robot would report them.

#include <array>
#include <cstdint>

#include "vantage/core/error.hpp"
#include "vantage/kinematics/arm_model.hpp"
#include "vantage/scene/scene.hpp"
#include "vantage/sensor_model/range_image.hpp"
#include "vantage/sensor_sim/scanner.hpp"

namespace vantage::sensor_sim {

/// NoiseSettings from the scene's noise section.
NoiseSettings noise_from(const scene::NoiseSetup& setup);

class SimulatedSensor {
 public:
  /// Builds the ray-casting scene. The sensor's own housing (frame 7) is left out: the scanner
  /// never sees itself. Throws ConfigError if the scene's sensor spec is invalid.
  SimulatedSensor(const scene::Scene& scene, kinematics::ArmModel arm);
  SimulatedSensor(const scene::Scene& scene, kinematics::ArmModel arm, const NoiseSettings& noise);

  const kinematics::ArmModel& arm() const { return arm_; }
  Scanner& scanner() { return scanner_; }
  const sensor_model::SensorSpec& spec() const { return scanner_.spec(); }
  /// Mesh ids: the object is 0, then the scene's obstacles in order, then links 0..6.
  static constexpr MeshId kObjectMesh = 0;
  MeshId link_mesh(int frame) const { return link_mesh_[static_cast<std::size_t>(frame)]; }

  /// Scan with the arm truly at `q_true` while it reports `q_reported`. Fails on non-finite
  /// joints (the arm's limits are not enforced here: the arm simulator owns them).
  Expected<sensor_model::RangeImage> scan(const kinematics::Joints& q_true, const kinematics::Joints& q_reported,
                                          std::uint64_t sequence, double stamp_s, ScanStats* stats = nullptr);

 private:
  kinematics::ArmModel arm_;
  Scanner scanner_;
  std::array<MeshId, 7> link_mesh_{};  // frames 0..6
  std::vector<geometry::Pose> poses_;  // scratch
};

}  // namespace vantage::sensor_sim
