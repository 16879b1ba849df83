#include "vantage/sensor_sim/scanner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include "vantage/core/splitmix.hpp"

namespace vantage::sensor_sim {
namespace {

sensor_model::SensorSpec checked(const sensor_model::SensorSpec& spec) {
  if (auto ok = spec.validate(); !ok) throw ConfigError("sensor spec: " + ok.error().message);
  return spec;
}

}  // namespace

Scanner::Scanner(const sensor_model::SensorSpec& spec, const NoiseSettings& noise)
    : rays_(checked(spec)), noise_(noise) {}

Expected<sensor_model::RangeImage> Scanner::scan(const geometry::Pose& T_world_sensor_true,
                                                 const ReportedState& reported,
                                                 std::span<const DynamicPose> dynamic, ScanStats* stats) {
  if (!geometry::is_finite(T_world_sensor_true) || !geometry::is_rigid(T_world_sensor_true, 1e-5)) {
    return fail(ErrorCode::kInvalidArgument, "true sensor pose is not finite and rigid");
  }
  if (auto ok = caster_.set_poses(dynamic); !ok) return std::unexpected(ok.error());

  const sensor_model::SensorSpec& spec = rays_.spec();
  const auto& cone = rays_.cone_pixels();
  const Eigen::Matrix3f R = T_world_sensor_true.linear().cast<float>();
  const Eigen::Vector3f origin = T_world_sensor_true.translation().cast<float>();
  world_dirs_.resize(cone.size());
  for (std::size_t i = 0; i < cone.size(); ++i) world_dirs_[i] = R * rays_.dir(cone[i]);
  hits_.resize(cone.size());
  // Cast from 0 so surfaces inside min range are seen (and reported as -Inf, per REP 117).
  caster_.cast(origin, world_dirs_, 0.0f, static_cast<float>(spec.max_range_m), hits_);

  sensor_model::RangeImage image;
  image.sequence = reported.sequence;
  image.stamp_s = reported.stamp_s;
  image.spec = spec;
  image.T_world_sensor = reported.T_world_sensor;
  image.joints_rad = reported.joints_rad;
  image.ranges_m.assign(static_cast<std::size_t>(spec.pixel_count()), std::numeric_limits<float>::quiet_NaN());

  std::mt19937_64 rng(splitmix64(noise_.seed ^ splitmix64(reported.sequence)));
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double cos_breakdown = std::cos(spec.breakdown_angle_rad);
  ScanStats s;
  s.in_cone = static_cast<int>(cone.size());
  s.mesh_hits.assign(static_cast<std::size_t>(caster_.mesh_count()), 0);
  for (std::size_t i = 0; i < cone.size(); ++i) {
    const RayHit& h = hits_[i];
    float& r = image.ranges_m[static_cast<std::size_t>(cone[i])];
    if (h.mesh < 0) {
      r = std::numeric_limits<float>::infinity();
      ++s.no_return;
      continue;
    }
    if (h.distance_m < spec.min_range_m) {
      r = -std::numeric_limits<float>::infinity();
      ++s.too_close;
      continue;
    }
    if (h.cos_incidence < cos_breakdown) {
      ++s.grazing;  // stays NaN: the beam returns no usable echo
      continue;
    }
    double range = h.distance_m;
    if (noise_.enabled) {
      const double sigma = spec.noise_sigma_m(range);
      double z = gauss(rng);
      if (noise_.clip_sigma > 0.0) {
        while (std::abs(z) > noise_.clip_sigma) z = gauss(rng);
      }
      // Keep the noisy value inside the reported interval so consumers never see a finite
      // value that contradicts the range limits.
      range = std::clamp(range + sigma * z, spec.min_range_m, spec.max_range_m);
    }
    r = static_cast<float>(range);
    ++s.valid;
    ++s.mesh_hits[static_cast<std::size_t>(h.mesh)];
    if (caster_.is_dynamic(h.mesh)) ++s.robot_hits;
  }
  if (stats) *stats = std::move(s);
  return image;
}

}  // namespace vantage::sensor_sim
