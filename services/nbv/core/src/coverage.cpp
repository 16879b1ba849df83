#include "vantage/nbv/coverage.hpp"

#include <cmath>
#include <cstdint>
#include <unordered_set>

namespace vantage::nbv {

CoverageEstimate estimate_coverage(std::span<const Eigen::Vector3f> model_points, std::span<const Eigen::Vector3d> targets,
                                   const map::OccupancyMap& map, const Eigen::AlignedBox3d& roi, double spacing_m) {
  const double s = spacing_m;
  const auto cell_of = [s](const Eigen::Vector3d& p) -> Eigen::Vector3i { return (p / s).array().floor().cast<int>(); };
  const auto pack = [](const Eigen::Vector3i& k) {
    return (static_cast<std::uint64_t>(k.x() + (1 << 20)) << 42) ^ (static_cast<std::uint64_t>(k.y() + (1 << 20)) << 21) ^
           static_cast<std::uint64_t>(k.z() + (1 << 20));
  };
  CoverageEstimate out;
  std::unordered_set<std::uint64_t> model_cells, unseen_cells;
  for (const auto& p : model_points)
    if (roi.contains(p.cast<double>())) model_cells.insert(pack(cell_of(p.cast<double>())));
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
    if (claim(pack(cell_of(t)))) ++out.target_cells;

  const auto& spec = map.spec();
  const Eigen::Vector3i lo = spec.key_at(roi.min()), hi = spec.key_at(roi.max());
  static const Eigen::Vector3i kNeighbours[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const Eigen::Vector3i k(x, y, z);
        if (!spec.contains(k)) continue;
        const map::Occupancy state = map.at_key(k);
        const Eigen::Vector3d centre = spec.center(k);
        if (state == map::Occupancy::kOccupied) {
          // Only voxels wholly inside the ROI: one that straddles its edge holds the support the ROI
          // starts just above (the bunny's pedestal top: 40 such cells, 5 points off the estimate).
          const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * spec.voxel_m);
          if (!roi.contains(centre - half) || !roi.contains(centre + half)) continue;
          const Eigen::Vector3i c = cell_of(centre);
          if (!modelled_near(c) && claim(pack(c))) ++out.map_only_cells;
          continue;
        }
        if (state != map::Occupancy::kUnknown) continue;
        bool frontier = false;
        for (const auto& d : kNeighbours) frontier = frontier || map.at_key(k + d) == map::Occupancy::kFree;
        if (frontier && claim(pack(cell_of(centre)))) ++out.frontier_cells;
      }
  return out;
}

}  // namespace vantage::nbv
