#pragma once
// The simulated range scanner: casts the sensor's ray table from the TRUE sensor pose, applies
// the URG-04LX range model (noise, breakdown angle, range limits) and returns a RangeImage
// stamped with the pose and joints AS REPORTED by the robot, exactly what hardware would give.

#include <cstdint>
#include <span>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/core/joints.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/sensor_model/range_image.hpp"
#include "vantage/sensor_sim/ray_caster.hpp"

namespace vantage::sensor_sim {

/// Range noise: Gaussian with the SensorSpec's sigma (URG-04LX: 10 mm to 1 m, 1 % beyond, read
/// as 3 sigma), drawn from a generator seeded by (seed, sequence) so every scan is reproducible.
struct NoiseSettings {
  bool enabled = true;       ///< false: exact ranges (tests, ground truth)
  std::uint64_t seed = 1;    ///< base seed; the scan's sequence number is mixed in
  double clip_sigma = 3.0;   ///< draws beyond +-clip_sigma sigma are redrawn (0: no clipping), so the
                             ///< specified +-10 mm / 1 % bound holds
};

/// What the robot reported at scan time: stamped into the image as is.
struct ReportedState {
  std::uint64_t sequence = 0;
  double stamp_s = 0.0;
  geometry::Pose T_world_sensor = geometry::Pose::Identity();  ///< FK of the reported joints
  Joints joints_rad = Joints::Zero();
};

/// Per-scan counts (what the pixels turned into), for logs and tests.
struct ScanStats {
  int in_cone = 0;       ///< pixels inside the cone
  int valid = 0;         ///< finite ranges
  int no_return = 0;     ///< +Inf: nothing within max range
  int too_close = 0;     ///< -Inf: closer than min range
  int grazing = 0;       ///< NaN: incidence beyond the breakdown angle
  int robot_hits = 0;    ///< finite returns on dynamic meshes (the arm seeing itself)
  std::vector<int> mesh_hits;  ///< finite returns per MeshId
};

class Scanner {
 public:
  /// Throws vantage::ConfigError when `spec` does not validate.
  Scanner(const sensor_model::SensorSpec& spec, const NoiseSettings& noise);

  const sensor_model::SensorSpec& spec() const { return rays_.spec(); }
  const sensor_model::RayTable& rays() const { return rays_; }
  const NoiseSettings& noise() const { return noise_; }
  void set_noise(const NoiseSettings& noise) { noise_ = noise; }

  /// The scene: add static and dynamic meshes here before scanning.
  RayCaster& caster() { return caster_; }
  const RayCaster& caster() const { return caster_; }

  /// One scan from `T_world_sensor_true`, with the dynamic meshes at `dynamic` (the others
  /// hidden). Fails on a non-rigid or non-finite pose, or an unknown dynamic mesh id.
  Expected<sensor_model::RangeImage> scan(const geometry::Pose& T_world_sensor_true,
                                          const ReportedState& reported,
                                          std::span<const DynamicPose> dynamic,
                                          ScanStats* stats = nullptr);

 private:
  sensor_model::RayTable rays_;
  NoiseSettings noise_;
  RayCaster caster_;
  std::vector<Eigen::Vector3f> world_dirs_;  // scratch, cone pixels only
  std::vector<RayHit> hits_;                 // scratch
};

}  // namespace vantage::sensor_sim
