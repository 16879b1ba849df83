#include "vantage/nbv/coverage.hpp"

#include <cmath>
#include <cstdint>
#include <unordered_set>

namespace vantage::nbv {
namespace {

// Calls f(key, voxel index) for every voxel of `map` whose key lies within `roi`, in index order.
template <class F>
void for_each_voxel_in(const map::OccupancyMap& map, const Eigen::AlignedBox3d& roi, F&& f) {
  const auto& spec = map.spec();
  const Eigen::Vector3i lo = spec.key_at(roi.min()), hi = spec.key_at(roi.max());
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const Eigen::Vector3i k(x, y, z);
        if (spec.contains(k)) f(k, static_cast<std::uint32_t>(spec.index(k)));
      }
}

// Unknown, with a free 6-neighbour: the sensor has not looked behind it.
bool is_frontier(const map::OccupancyMap& map, const Eigen::Vector3i& k) {
  static const Eigen::Vector3i kNeighbours[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  if (map.at_key(k) != map::Occupancy::kUnknown) return false;
  for (const auto& d : kNeighbours)
    if (map.at_key(k + d) == map::Occupancy::kFree) return true;
  return false;
}

std::uint64_t pack(const Eigen::Vector3i& k) {
  return (static_cast<std::uint64_t>(k.x() + (1 << 20)) << 42) ^ (static_cast<std::uint64_t>(k.y() + (1 << 20)) << 21) ^
         static_cast<std::uint64_t>(k.z() + (1 << 20));
}

Eigen::Vector3i cell_of(const Eigen::Vector3d& p, double spacing_m) { return (p / spacing_m).array().floor().cast<int>(); }

}  // namespace

std::uint64_t coverage_cell_key(const Eigen::Vector3d& p, double spacing_m) { return pack(cell_of(p, spacing_m)); }

std::size_t FrontierLooks::add_scan(const sensor_model::RangeImage& image, const geometry::Pose& T_world_sensor,
                                    const map::OccupancyMap& map, const Eigen::AlignedBox3d& roi) {
  const auto& spec = image.spec;
  const Eigen::Vector3d origin = T_world_sensor.translation();
  const Eigen::Matrix3d R_sensor_world = T_world_sensor.linear().transpose();
  std::unordered_map<std::uint32_t, std::uint8_t> kept;
  std::size_t looked = 0;
  for_each_voxel_in(map, roi, [&](const Eigen::Vector3i& k, std::uint32_t index) {
    if (!is_frontier(map, k)) return;
    const auto old = misses_.find(index);
    std::uint8_t n = old == misses_.end() ? 0 : old->second;
    const Eigen::Vector3d v = map.spec().center(k) - origin;
    const double dist = v.norm();
    if (dist >= spec.min_range_m && dist <= spec.max_range_m) {
      if (const auto pixel = sensor_model::pixel_towards(spec, R_sensor_world * (v / dist))) {
        const double r = image.ranges_m[static_cast<std::size_t>(*pixel)];
        if (!(std::isfinite(r) && dist - r > near_occluder_m_)) {  // not behind a farther occluder
          ++looked;
          if (n < 255) ++n;
        }
      }
    }
    if (n > 0) kept.emplace(index, n);
  });
  misses_ = std::move(kept);
  return looked;
}

CoverageEstimate estimate_coverage(std::span<const Eigen::Vector3f> model_points, std::span<const Eigen::Vector3d> targets,
                                   const map::OccupancyMap& map, const Eigen::AlignedBox3d& roi, double spacing_m,
                                   const FrontierLooks* looks, std::vector<Eigen::Vector3d>* frontier_voxels) {
  const auto cell = [spacing_m](const Eigen::Vector3d& p) { return cell_of(p, spacing_m); };
  CoverageEstimate out;
  std::unordered_set<std::uint64_t> model_cells, unseen_cells, given_up;
  for (const auto& p : model_points)
    if (roi.contains(p.cast<double>())) model_cells.insert(pack(cell(p.cast<double>())));
  out.model_cells = model_cells.size();
  const auto modelled_near = [&](const Eigen::Vector3i& c) {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (model_cells.contains(pack(c + Eigen::Vector3i(dx, dy, dz)))) return true;
    return false;
  };
  // Inserts a possibly unseen cell; true when it is new.
  const auto claim = [&](std::uint64_t key) { return !model_cells.contains(key) && unseen_cells.insert(key).second; };
  for (const auto& t : targets)
    if (claim(pack(cell(t)))) ++out.target_cells;

  const auto& spec = map.spec();
  for_each_voxel_in(map, roi, [&](const Eigen::Vector3i& k, std::uint32_t index) {
    const Eigen::Vector3d centre = spec.center(k);
    if (map.at_key(k) == map::Occupancy::kOccupied) {
      // Only voxels wholly inside the ROI: one that straddles its edge holds the support the ROI
      // starts just above (the bunny's pedestal top: 40 such cells, 5 points off the estimate).
      const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * spec.voxel_m);
      if (!roi.contains(centre - half) || !roi.contains(centre + half)) return;
      const Eigen::Vector3i c = cell(centre);
      if (!modelled_near(c) && claim(pack(c))) ++out.map_only_cells;
      return;
    }
    if (!is_frontier(map, k)) return;
    const std::uint64_t key = pack(cell(centre));
    if (looks && looks->given_up(index)) {
      given_up.insert(key);
    } else if (claim(key)) {
      ++out.frontier_cells;
      if (frontier_voxels) frontier_voxels->push_back(centre);
    }
  });
  for (const std::uint64_t key : given_up) out.given_up_cells += !model_cells.contains(key) && !unseen_cells.contains(key);
  return out;
}

}  // namespace vantage::nbv
