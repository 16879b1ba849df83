#pragma once
// The coverage estimate that drives termination, from what the model and the map hold (never the
// ground truth): modelled surface cells against modelled plus possibly unseen cells.

#include <cstddef>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vantage/geometry/geometry.hpp"
#include "vantage/map/occupancy_map.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::nbv {

/// The estimate and its parts, each a count of cells of `spacing_m` inside the ROI.
struct CoverageEstimate {
  std::size_t model_cells = 0;     ///< cells holding a model point
  std::size_t target_cells = 0;    ///< possibly unseen: a target without a model point
  std::size_t frontier_cells = 0;  ///< possibly unseen: unknown space next to free space, no model point
  std::size_t map_only_cells = 0;  ///< possibly unseen: the map's surface with no model point in or around the cell
  std::size_t given_up_cells = 0;  ///< not counted: frontier cells whose every frontier voxel FrontierLooks gave up
  double value() const {           ///< model / (model + possibly unseen), 0 when there is nothing
    const double total = static_cast<double>(model_cells + unseen_cells());
    return total > 0 ? static_cast<double>(model_cells) / total : 0.0;
  }
  std::size_t unseen_cells() const { return target_cells + frontier_cells + map_only_cells; }
};

/// The frontier voxels the sensor looked at without resolving them. A scan looks at a frontier
/// voxel (unknown, next to free, inside the ROI) when the voxel is within its range and cone and
/// the pixel towards it returned at most `near_occluder_m` in front of it, or at or beyond it, or
/// nothing: the same evidence that counts a miss for a target (TargetSet::weigh_evidence). A voxel
/// so looked at that stays unknown lies just behind surface already seen (the object's inside at
/// the grid's resolution, or the shadow of a grazing view), and after `max_misses` looks it is
/// given up: the estimate stops counting it. A farther return is an occluder another view may see
/// past, and is no look. Without this the estimate ended full bunny runs 2.4-6.3 points below the
/// truth on 25-61 such cells no view resolves (services/nbv/README.md, "The coverage estimate against the truth").
class FrontierLooks {
 public:
  /// `max_misses` 0: never give up (the estimate as without it).
  FrontierLooks(int max_misses, double near_occluder_m) : max_misses_(max_misses), near_occluder_m_(near_occluder_m) {}
  /// Counts this scan's looks at the frontier voxels of `map` inside `roi`, and forgets the voxels
  /// no longer on the frontier. Returns the number of voxels it looked at.
  std::size_t add_scan(const sensor_model::RangeImage& image, const geometry::Pose& T_world_sensor, const map::OccupancyMap& map,
                       const Eigen::AlignedBox3d& roi);
  bool given_up(std::uint32_t voxel_index) const {
    if (max_misses_ == 0) return false;
    const auto it = misses_.find(voxel_index);
    return it != misses_.end() && it->second >= max_misses_;
  }
  std::size_t tracked() const { return misses_.size(); }

 private:
  int max_misses_;
  double near_occluder_m_;
  std::unordered_map<std::uint32_t, std::uint8_t> misses_;  // by voxel index, frontier voxels only
};

/// The key of the estimate's cell of `spacing_m` that holds `p` (audits count by the same cells).
std::uint64_t coverage_cell_key(const Eigen::Vector3d& p, double spacing_m);

/// Unseen surface can only lie in unknown space: every cell of the ROI where unknown space meets
/// known free space (the frontier the sensor has not looked behind) counts as possibly unseen,
/// and so does every target cell. Surface the map holds but the model does not (an occupied voxel
/// with no model point in its cell or the 26 around it) counts too: scans that registration
/// refused carve the map all the same, and without it the estimate rose to 95 % over a model
/// frozen at its first scan; only voxels wholly inside the ROI (one straddling its floor holds the
/// support the object stands on). Each cell counts once, in the first part that claims it (targets,
/// then the map's voxels in index order). Frontier voxels that `looks` gave up claim no cell.
/// `frontier_voxels`, when given, receives the centre of the voxel that claimed each frontier cell
/// (for audits against the ground truth: vantage_estimate_audit).
CoverageEstimate estimate_coverage(std::span<const Eigen::Vector3f> model_points, std::span<const Eigen::Vector3d> targets,
                                   const map::OccupancyMap& map, const Eigen::AlignedBox3d& roi, double spacing_m,
                                   const FrontierLooks* looks = nullptr, std::vector<Eigen::Vector3d>* frontier_voxels = nullptr);

}  // namespace vantage::nbv
