#pragma once
// The range sensor's model and its data: a width x height image on an equidistant angular grid
// inside a cone (the paper's swept Hokuyo URG-04LX). Shared by the simulator, mapping,
// registration and NBV so that all of them agree on which ray each pixel is.

#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "vantage/core/error.hpp"
#include "vantage/core/joints.hpp"
#include "vantage/geometry/geometry.hpp"

namespace vantage::sensor_model {

/// Sensor parameters. Defaults follow the paper's scanner: 256x256, pi/4 cone, ~3 m range.
struct SensorSpec {
  int width = 256;                                    ///< pixels per row
  int height = 256;                                   ///< rows
  double fov_rad = std::numbers::pi / 4.0;            ///< full apex angle of the viewing cone
  double min_range_m = 0.06;                          ///< closer returns are -Inf (URG-04LX: 60 mm)
  double max_range_m = 3.0;                           ///< farther surfaces give +Inf (no return)
  double breakdown_angle_rad = 75.0 * std::numbers::pi / 180.0;  ///< max incidence with a return
  double noise_near_m = 0.010;         ///< URG-04LX accuracy bound up to `noise_near_limit_m` (3 sigma)
  double noise_near_limit_m = 1.0;     ///< distance where the 1 % rule takes over
  double noise_far_fraction = 0.01;    ///< accuracy bound beyond, as a fraction of range (3 sigma)

  /// Checks sizes, angles and ranges; the message names the bad field.
  Expected<void> validate() const;
  /// One-sigma range noise at `range_m` (bounds above read as 3 sigma).
  double noise_sigma_m(double range_m) const {
    return (range_m <= noise_near_limit_m ? noise_near_m : noise_far_fraction * range_m) / 3.0;
  }
  int pixel_count() const { return width * height; }
};

/// Angular model (docs/contracts.md): pixel (u, v) -> offsets ax, ay from the axis; t = |(ax, ay)|;
/// direction (sin t * ax/t, sin t * ay/t, cos t) in the sensor frame (z forward, x right, y down).
/// Pixels with t > fov/2 are outside the cone.
struct PixelAngles {
  double ax_rad;
  double ay_rad;
};
PixelAngles pixel_angles(const SensorSpec& spec, int u, int v);
Eigen::Vector3d ray_direction(const SensorSpec& spec, int u, int v);
bool in_cone(const SensorSpec& spec, int u, int v);
/// The inverse: the index v * width + u of the pixel whose ray is nearest the unit direction
/// `d_sensor` (sensor frame), or nullopt when that pixel lies outside the cone.
std::optional<int> pixel_towards(const SensorSpec& spec, const Eigen::Vector3d& d_sensor);

/// Unit ray directions of every pixel, precomputed once per sensor.
class RayTable {
 public:
  explicit RayTable(const SensorSpec& spec);

  const SensorSpec& spec() const { return spec_; }
  int size() const { return static_cast<int>(directions_.size()); }
  const Eigen::Vector3f& dir(int index) const { return directions_[static_cast<std::size_t>(index)]; }
  bool in_cone(int index) const { return in_cone_[static_cast<std::size_t>(index)] != 0; }
  /// Indices of the pixels inside the cone, ascending.
  const std::vector<int>& cone_pixels() const { return cone_pixels_; }

 private:
  SensorSpec spec_;
  std::vector<Eigen::Vector3f> directions_;
  std::vector<std::uint8_t> in_cone_;
  std::vector<int> cone_pixels_;
};

/// One range image and the state of the robot when it was taken, as the robot measured it.
struct RangeImage {
  std::uint64_t sequence = 0;       ///< scan sequence number within a run
  double stamp_s = 0.0;             ///< acquisition time
  SensorSpec spec;                  ///< geometry of the image (width, height, fov, ranges)
  std::vector<float> ranges_m;      ///< row-major, REP 117: NaN invalid, +Inf no return, -Inf too close
  geometry::Pose T_world_sensor = geometry::Pose::Identity();  ///< forward kinematics of measured joints
  Joints joints_rad = Joints::Zero();                           ///< measured joint state at scan time

  /// Size, finiteness of the pose, and spec checks; the message says what is wrong.
  Expected<void> validate() const;
  float at(int u, int v) const { return ranges_m[static_cast<std::size_t>(v * spec.width + u)]; }
};

/// A hit point and the pixel it came from.
struct ScanPoint {
  Eigen::Vector3f point;
  int pixel;
};

/// The finite returns of `image` as points in the world frame (T_world_sensor applied) or, with
/// `in_sensor_frame`, in the sensor frame.
std::vector<ScanPoint> to_points(const RangeImage& image, const RayTable& rays, bool in_sensor_frame = false);

}  // namespace vantage::sensor_model
