#pragma once
// Analytic test scenes for the map tests and benchmark: spheres and axis-aligned boxes, ray cast
// exactly through the sensor model's RayTable, with the sensor's Gaussian range noise.

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "vantage/geometry/geometry.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::map::test {

struct SceneSphere {
  Eigen::Vector3d center;
  double radius;
};
struct SceneBox {
  Eigen::Vector3d lo, hi;
};

struct Scene {
  std::vector<SceneSphere> spheres;
  std::vector<SceneBox> boxes;

  /// Distance to the first surface along the unit ray, +Inf if none.
  double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& s : spheres) {
      const Eigen::Vector3d oc = o - s.center;
      const double b = oc.dot(d), c = oc.squaredNorm() - s.radius * s.radius;
      const double disc = b * b - c;
      if (disc < 0) continue;
      const double sq = std::sqrt(disc);
      double t = -b - sq;
      if (t < 1e-9) t = -b + sq;
      if (t > 1e-9 && t < best) best = t;
    }
    for (const auto& bx : boxes) {
      double t0 = 0, t1 = std::numeric_limits<double>::infinity();
      bool hit = true;
      for (int a = 0; a < 3 && hit; ++a) {
        if (std::abs(d[a]) < 1e-15) {
          if (o[a] < bx.lo[a] || o[a] > bx.hi[a]) hit = false;
          continue;
        }
        double ta = (bx.lo[a] - o[a]) / d[a], tb = (bx.hi[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (t0 > t1) hit = false;
      }
      if (hit && t0 > 1e-9 && t0 < best) best = t0;
    }
    return best;
  }
};

/// The benchmark scene: an object (sphere r 0.15 m) 1 m in front of the sensor and a wall 2 m away,
/// plus a floor; sensors are placed around the object looking at it.
inline Scene object_and_backdrop() {
  Scene s;
  s.spheres.push_back({Eigen::Vector3d(0.0, 0.0, 0.6), 0.15});
  s.boxes.push_back({Eigen::Vector3d(-0.05, -0.05, 0.0), Eigen::Vector3d(0.05, 0.05, 0.45)});  // pedestal
  s.boxes.push_back({Eigen::Vector3d(-1.25, 1.0, 0.0), Eigen::Vector3d(1.25, 1.05, 2.0)});     // back wall y = 1
  s.boxes.push_back({Eigen::Vector3d(-1.25, -1.25, 0.0), Eigen::Vector3d(1.25, 1.25, 0.02)});  // floor
  return s;
}

/// Sensor pose number `k` of `n` on an arc around the object at `distance_m`, looking at it.
inline geometry::Pose orbit_pose(int k, int n, double distance_m = 1.0) {
  const double a = -M_PI / 2 + (n > 1 ? (k - (n - 1) / 2.0) * (M_PI / 2) / (n - 1) : 0.0);  // +-45 deg about -y
  const Eigen::Vector3d target(0.0, 0.0, 0.6);
  const double elev = 0.15 * std::sin(k * 1.3);
  const Eigen::Vector3d pos = target + distance_m * Eigen::Vector3d(std::cos(a) * std::cos(elev), std::sin(a) * std::cos(elev), std::sin(elev));
  return geometry::look_along(pos, target - pos, 0.0);
}

inline sensor_model::RangeImage render(const Scene& scene, const sensor_model::RayTable& rays, const geometry::Pose& T_world_sensor,
                                       std::uint64_t seq, std::uint32_t seed, bool noise = true) {
  sensor_model::RangeImage img;
  img.sequence = seq;
  img.spec = rays.spec();
  img.T_world_sensor = T_world_sensor;
  img.ranges_m.assign(static_cast<std::size_t>(rays.size()), std::numeric_limits<float>::quiet_NaN());
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Eigen::Vector3d o = T_world_sensor.translation();
  for (const int i : rays.cone_pixels()) {
    const Eigen::Vector3d d = T_world_sensor.linear() * rays.dir(i).cast<double>();
    double r = scene.cast(o, d);
    if (std::isfinite(r) && noise) r += img.spec.noise_sigma_m(r) * n01(rng);
    if (!std::isfinite(r) || r > img.spec.max_range_m) img.ranges_m[static_cast<std::size_t>(i)] = std::numeric_limits<float>::infinity();
    else if (r < img.spec.min_range_m) img.ranges_m[static_cast<std::size_t>(i)] = -std::numeric_limits<float>::infinity();
    else img.ranges_m[static_cast<std::size_t>(i)] = static_cast<float>(r);
  }
  return img;
}

}  // namespace vantage::map::test
