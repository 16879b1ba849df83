#pragma once
// An exactly ray-cast test scene for the NBV tests: a 0.2 m box on the floor z = 0.
#include <cmath>
#include <limits>

#include "vantage/geometry/geometry.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::nbv::testing {

inline const Eigen::AlignedBox3d kBox(Eigen::Vector3d(-0.1, -0.1, 0.0), Eigen::Vector3d(0.1, 0.1, 0.2));

// Nearest hit of the box or the floor z = 0 (+Inf when none within 3 m).
inline float cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  if (d.z() < 0) best = -o.z() / d.z();
  double t0 = 0, t1 = 1e9;
  bool hit = true;
  for (int a = 0; a < 3 && hit; ++a) {
    if (std::fabs(d[a]) < 1e-15) {
      hit = o[a] >= kBox.min()[a] && o[a] <= kBox.max()[a];
      continue;
    }
    double ta = (kBox.min()[a] - o[a]) / d[a], tb = (kBox.max()[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    hit = t0 <= t1;
  }
  if (hit && t0 > 0) best = std::min(best, t0);
  return best <= 3.0 ? static_cast<float>(best) : std::numeric_limits<float>::infinity();
}

inline sensor_model::RangeImage scan(const Eigen::Vector3d& origin, const sensor_model::RayTable& rays, std::uint64_t seq) {
  sensor_model::RangeImage img;
  img.sequence = seq;
  img.spec = rays.spec();
  img.T_world_sensor = geometry::look_along(origin, Eigen::Vector3d(0, 0, 0.1) - origin, 0.0);
  img.ranges_m.assign(static_cast<std::size_t>(rays.size()), std::numeric_limits<float>::quiet_NaN());
  for (int i = 0; i < rays.size(); ++i) {
    if (!rays.in_cone(i)) continue;
    const Eigen::Vector3d d = img.T_world_sensor.linear() * rays.dir(i).cast<double>();
    img.ranges_m[static_cast<std::size_t>(i)] = cast(origin, d);
  }
  return img;
}

inline std::vector<Eigen::Vector3f> hits(const sensor_model::RangeImage& img, const sensor_model::RayTable& rays) {
  std::vector<Eigen::Vector3f> out;
  for (const auto& p : sensor_model::to_points(img, rays)) out.push_back(p.point);
  return out;
}

inline double dist_to_box_surface(const Eigen::Vector3d& p) {
  const Eigen::Vector3d c = p.cwiseMax(kBox.min()).cwiseMin(kBox.max());
  if (c != p) return (c - p).norm();
  const Eigen::Vector3d a = (p - kBox.min()).cwiseMin(kBox.max() - p);
  return a.minCoeff();
}

}  // namespace vantage::nbv::testing
