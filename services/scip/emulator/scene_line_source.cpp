#include "scene_line_source.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include "vantage/core/splitmix.hpp"

namespace vantage::scip::emulator {
namespace {

double sys_s() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }
double steady_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

}  // namespace

SceneLineSource::SceneLineSource(const scene::Scene& scene, kinematics::ArmModel arm, const sensor_sim::NoiseSettings& noise,
                                 double max_range_m)
    : sim_(scene, std::move(arm), noise),
      spec_(scene.setup.sensor.spec),
      noise_(noise),
      max_range_m_(max_range_m),
      sys_minus_steady_s_(sys_s() - steady_s()) {
  // Mounted as the driver expects (docs/contracts.md): the scan plane holds joint 6's axis.
  if (auto axis = sweep_axis(sim_.arm())) beam_u_ = axis->beam_u.cast<float>();
}

void SceneLineSource::set_fixed(const kinematics::Joints& q) {
  std::lock_guard lock(mutex_);
  fixed_ = q;
}

void SceneLineSource::add_true_state(double stamp_s, const kinematics::Joints& q) {
  std::lock_guard lock(mutex_);
  truth_.add(stamp_s, q);
  truth_.prune_before(stamp_s - 30.0);
}

void SceneLineSource::measure(double t_s, std::span<const double> angles, std::span<float> ranges) {
  ++lines_;
  std::optional<kinematics::Joints> q;
  {
    std::lock_guard lock(mutex_);
    // The line's instant on the system clock, where arm_sim stamps its states.
    q = fixed_ ? fixed_ : truth_.at(t_s + sys_minus_steady_s_, 0.25);
  }
  if (!q) {
    ++lines_without_state_;
    for (auto& r : ranges) r = std::numeric_limits<float>::quiet_NaN();
    return;
  }
  const kinematics::ArmModel& arm = sim_.arm();
  arm.link_poses(*q, poses_);
  std::array<sensor_sim::DynamicPose, 7> dynamic;
  for (int f = 0; f < 7; ++f) dynamic[static_cast<std::size_t>(f)] = {sim_.link_mesh(f), poses_[static_cast<std::size_t>(f)]};
  auto& caster = sim_.scanner().caster();
  (void)caster.set_poses(dynamic);
  const geometry::Pose& T = poses_[kinematics::ArmModel::kSensorFrame];
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f origin = T.translation().cast<float>();
  // The scan plane: beam_u and the optical axis (docs/contracts.md, "The swept line scanner").
  dirs_.resize(angles.size());
  for (std::size_t i = 0; i < angles.size(); ++i) {
    dirs_[i] = R * (static_cast<float>(std::sin(angles[i])) * beam_u_ + static_cast<float>(std::cos(angles[i])) * Eigen::Vector3f::UnitZ());
  }
  hits_.resize(angles.size());
  caster.cast(origin, dirs_, 0.0f, static_cast<float>(max_range_m_), hits_);
  std::mt19937_64 rng(splitmix64(noise_.seed ^ splitmix64(lines_)));
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double cos_breakdown = std::cos(spec_.breakdown_angle_rad);
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const auto& h = hits_[i];
    if (h.mesh < 0) {
      ranges[i] = std::numeric_limits<float>::infinity();
      continue;
    }
    if (h.cos_incidence < cos_breakdown) {
      ranges[i] = std::numeric_limits<float>::quiet_NaN();  // no usable echo at grazing incidence
      continue;
    }
    double r = h.distance_m;
    if (noise_.enabled) {
      double z = gauss(rng);
      if (noise_.clip_sigma > 0.0) {
        while (std::abs(z) > noise_.clip_sigma) z = gauss(rng);
      }
      r += spec_.noise_sigma_m(r) * z;
    }
    ranges[i] = static_cast<float>(r);
  }
}

}  // namespace vantage::scip::emulator
