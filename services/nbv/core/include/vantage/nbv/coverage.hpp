#pragma once
// The coverage estimate that drives termination, from what the model and the map hold (never the
// ground truth): modelled surface cells against modelled plus possibly unseen cells.

#include <cstddef>
#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vantage/map/occupancy_map.hpp"

namespace vantage::nbv {

/// The estimate and its parts, each a count of cells of `spacing_m` inside the ROI.
struct CoverageEstimate {
  std::size_t model_cells = 0;     ///< cells holding a model point
  std::size_t target_cells = 0;    ///< possibly unseen: a target without a model point
  std::size_t frontier_cells = 0;  ///< possibly unseen: unknown space next to free space, no model point
  std::size_t map_only_cells = 0;  ///< possibly unseen: the map's surface with no model point in or around the cell
  double value() const {           ///< model / (model + possibly unseen), 0 when there is nothing
    const double total = static_cast<double>(model_cells + unseen_cells());
    return total > 0 ? static_cast<double>(model_cells) / total : 0.0;
  }
  std::size_t unseen_cells() const { return target_cells + frontier_cells + map_only_cells; }
};

/// Unseen surface can only lie in unknown space: every cell of the ROI where unknown space meets
/// known free space (the frontier the sensor has not looked behind) counts as possibly unseen,
/// and so does every target cell. Surface the map holds but the model does not (an occupied voxel
/// with no model point in its cell or the 26 around it) counts too: scans that registration
/// refused carve the map all the same, and without it the estimate rose to 95 % over a model
/// frozen at its first scan; only voxels wholly inside the ROI (one straddling its floor holds the
/// support the object stands on). Each cell counts once, in the first part that claims it (targets,
/// then the map's voxels in index order).
CoverageEstimate estimate_coverage(std::span<const Eigen::Vector3f> model_points, std::span<const Eigen::Vector3d> targets,
                                   const map::OccupancyMap& map, const Eigen::AlignedBox3d& roi, double spacing_m);

}  // namespace vantage::nbv
