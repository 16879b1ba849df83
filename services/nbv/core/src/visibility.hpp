#pragma once
// The visibility predicates shared by the fast search and the brute-force reference, written once
// so that both evaluate bit-identical floating-point expressions: any difference between them then
// comes from the search's geometry (caps, lookups, occlusion walk), which is what is under test.

#include <cmath>

#include <Eigen/Core>

namespace vantage::nbv::detail {

/// Position p lies in the target's observation cone and range: returns the distance (or -1).
inline double cone_and_range(const Eigen::Vector3d& p, const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                             double cos_breakdown, double min_range, double max_range) {
  const Eigen::Vector3d v = p - x;
  const double dist = std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z());
  if (!(dist >= min_range && dist <= max_range)) return -1.0;
  const double c = v.x() * n.x() + v.y() * n.y() + v.z() * n.z();
  return c >= cos_breakdown * dist ? dist : -1.0;
}

/// Unit direction from the viewpoint position to the target (the ranging ray), in float.
struct Dir {
  float x, y, z;
};
inline Dir ranging_direction(const Eigen::Vector3d& p, const Eigen::Vector3d& x, double dist) {
  const double inv = 1.0 / dist;
  return {static_cast<float>((x.x() - p.x()) * inv), static_cast<float>((x.y() - p.y()) * inv),
          static_cast<float>((x.z() - p.z()) * inv)};
}

/// Orientation axis (ax, ay, az) has the ranging ray inside its gaze cone.
inline bool in_gaze(float ax, float ay, float az, const Dir& u, float cos_half_fov) {
  const float d = ax * u.x + ay * u.y + az * u.z;
  return d >= cos_half_fov;
}

/// Where the ranging ray's occlusion test starts: `clearance` from the target towards p.
inline Eigen::Vector3d ray_start(const Eigen::Vector3d& p, const Eigen::Vector3d& x, double dist, double clearance) {
  return x + (p - x) * (clearance / dist);
}

}  // namespace vantage::nbv::detail
