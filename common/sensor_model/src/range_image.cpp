#include "vantage/sensor_model/range_image.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace vantage::sensor_model {

Expected<void> SensorSpec::validate() const {
  if (width <= 0 || height <= 0 || width > 4096 || height > 4096) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("image size {}x{} outside 1..4096", width, height));
  }
  if (!(fov_rad > 0.0 && fov_rad < std::numbers::pi)) {
    return fail(ErrorCode::kInvalidArgument, fmt::format("fov_rad {} outside (0, pi)", fov_rad));
  }
  if (!(min_range_m >= 0.0 && max_range_m > min_range_m && std::isfinite(max_range_m))) {
    return fail(ErrorCode::kInvalidArgument,
                fmt::format("ranges min {} max {}: need 0 <= min < max < inf", min_range_m, max_range_m));
  }
  if (!(breakdown_angle_rad > 0.0 && breakdown_angle_rad <= std::numbers::pi / 2)) {
    return fail(ErrorCode::kInvalidArgument,
                fmt::format("breakdown_angle_rad {} outside (0, pi/2]", breakdown_angle_rad));
  }
  if (!(noise_near_m >= 0.0 && noise_near_limit_m >= 0.0 && noise_far_fraction >= 0.0)) {
    return fail(ErrorCode::kInvalidArgument, "noise parameters must be >= 0");
  }
  return {};
}

PixelAngles pixel_angles(const SensorSpec& spec, int u, int v) {
  return {((u + 0.5) / spec.width - 0.5) * spec.fov_rad, ((v + 0.5) / spec.height - 0.5) * spec.fov_rad};
}

Eigen::Vector3d ray_direction(const SensorSpec& spec, int u, int v) {
  const auto [ax, ay] = pixel_angles(spec, u, v);
  const double t = std::hypot(ax, ay);
  if (t < 1e-15) return Eigen::Vector3d::UnitZ();
  const double s = std::sin(t) / t;
  return {s * ax, s * ay, std::cos(t)};
}

bool in_cone(const SensorSpec& spec, int u, int v) {
  const auto [ax, ay] = pixel_angles(spec, u, v);
  return std::hypot(ax, ay) <= 0.5 * spec.fov_rad;
}

std::optional<int> pixel_towards(const SensorSpec& spec, const Eigen::Vector3d& d_sensor) {
  const double t = std::acos(std::clamp(d_sensor.z(), -1.0, 1.0));
  if (t > 0.5 * spec.fov_rad) return std::nullopt;
  const double s = t > 1e-12 ? t / std::sin(t) : 1.0;  // (ax, ay) = t * (x, y) / sin t
  const int u = static_cast<int>(std::floor((s * d_sensor.x() / spec.fov_rad + 0.5) * spec.width));
  const int v = static_cast<int>(std::floor((s * d_sensor.y() / spec.fov_rad + 0.5) * spec.height));
  if (u < 0 || u >= spec.width || v < 0 || v >= spec.height || !in_cone(spec, u, v)) return std::nullopt;
  return v * spec.width + u;
}

RayTable::RayTable(const SensorSpec& spec) : spec_(spec) {
  const auto n = static_cast<std::size_t>(spec.pixel_count());
  directions_.resize(n);
  in_cone_.resize(n);
  for (int v = 0; v < spec.height; ++v) {
    for (int u = 0; u < spec.width; ++u) {
      const int i = v * spec.width + u;
      directions_[static_cast<std::size_t>(i)] = ray_direction(spec, u, v).cast<float>();
      const bool inside = sensor_model::in_cone(spec, u, v);
      in_cone_[static_cast<std::size_t>(i)] = inside ? 1 : 0;
      if (inside) cone_pixels_.push_back(i);
    }
  }
}

Expected<void> RangeImage::validate() const {
  if (auto ok = spec.validate(); !ok) return ok;
  const auto expected = static_cast<std::size_t>(spec.pixel_count());
  if (ranges_m.size() != expected) {
    return fail(ErrorCode::kInvalidArgument,
                fmt::format("ranges has {} values, expected width x height = {}", ranges_m.size(), expected));
  }
  if (!geometry::is_rigid(T_world_sensor, 1e-4)) {
    return fail(ErrorCode::kInvalidArgument, "T_world_sensor is not a finite rigid transform");
  }
  for (double q : joints_rad) {
    if (!std::isfinite(q)) return fail(ErrorCode::kInvalidArgument, "joint state has a non-finite value");
  }
  for (float r : ranges_m) {
    if (std::isfinite(r) && r < 0.0f) {
      return fail(ErrorCode::kInvalidArgument, fmt::format("negative range {}", r));
    }
  }
  return {};
}

std::vector<ScanPoint> to_points(const RangeImage& image, const RayTable& rays, bool in_sensor_frame) {
  std::vector<ScanPoint> out;
  out.reserve(rays.cone_pixels().size());
  const Eigen::Isometry3f T = image.T_world_sensor.cast<float>();
  for (int i : rays.cone_pixels()) {
    const float r = image.ranges_m[static_cast<std::size_t>(i)];
    if (!std::isfinite(r)) continue;
    const Eigen::Vector3f p = rays.dir(i) * r;
    out.push_back({in_sensor_frame ? p : Eigen::Vector3f(T * p), i});
  }
  return out;
}

}  // namespace vantage::sensor_model
