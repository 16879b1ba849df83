#include "vantage/nbv/coverage_estimate.hpp"

#include <cmath>
#include <numbers>
#include <unordered_set>

namespace vantage::nbv {

CoverageEstimate estimate_coverage(std::span<const Eigen::Vector3f> points, std::span<const Eigen::Vector3f> normals,
                                   const map::OccupancyMap& map, const CoverageEstimateSettings& settings) {
  CoverageEstimate out;
  std::unordered_set<std::uint64_t> seen_cells;
  const double inv = 1.0 / settings.sample_voxel_m;
  const auto cell_key = [&](const Eigen::Vector3f& p) {
    const auto q = [&](float v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v * inv)) + (1 << 20)); };
    return (q(p.x()) << 42) | (q(p.y()) << 21) | q(p.z());
  };
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!seen_cells.insert(cell_key(points[i])).second) continue;
    ++out.points;
    const Eigen::Vector3d p = points[i].cast<double>();
    Eigen::Vector3d n = i < normals.size() ? normals[i].cast<double>() : Eigen::Vector3d::Zero();
    bool open = false;
    if (n.squaredNorm() < 0.25) {  // no normal: probe the six axis neighbours at the ring radius
      for (int axis = 0; axis < 3 && !open; ++axis) {
        for (double sign : {-1.0, 1.0}) {
          Eigen::Vector3d probe = p;
          probe[axis] += sign * settings.ring_radius_m;
          if (map.at(probe) == map::Occupancy::kUnknown) open = true;
        }
      }
    } else {
      n.normalize();
      const Eigen::Vector3d t1 = n.unitOrthogonal();
      const Eigen::Vector3d t2 = n.cross(t1);
      const Eigen::Vector3d base = p + settings.lift_m * n;
      if (map.at(base) == map::Occupancy::kUnknown) open = true;
      for (int k = 0; k < settings.ring_samples && !open; ++k) {
        const double a = 2.0 * std::numbers::pi * k / settings.ring_samples;
        const Eigen::Vector3d probe = base + settings.ring_radius_m * (std::cos(a) * t1 + std::sin(a) * t2);
        if (map.at(probe) == map::Occupancy::kUnknown) open = true;
      }
    }
    if (open) ++out.open;
  }
  out.closed_fraction = out.points == 0 ? 0.0 : 1.0 - static_cast<double>(out.open) / static_cast<double>(out.points);
  return out;
}

}  // namespace vantage::nbv
