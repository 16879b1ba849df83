#pragma once
// What to scan (paper Section III-C): target points on the occlusion lines of a range image's
// discontinuities, next to the seen surface at either end (P_t1 beside the occluding edge, P_t2
// beside the occluded far surface, Figure 2), P_t1 also where a return borders empty space (the
// object's silhouette), and the set of targets kept across scans.

#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::map {
class OccupancyMap;
}

namespace vantage::nbv {

enum class TargetKind : std::uint8_t {
  kNearEdge = 1,  ///< P_t1: on the occlusion line next to the occluding (near) surface P_b1 (a jump's or a silhouette's)
  kFarSide = 2,   ///< P_t2: on the occlusion line next to the occluded (far) surface P_b2
};

struct Target {
  std::uint64_t id = 0;              ///< unique within a TargetSet
  std::uint64_t scan_sequence = 0;   ///< the scan that produced it
  TargetKind kind = TargetKind::kFarSide;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();       ///< the target point, world
  Eigen::Vector3d surface_m = Eigen::Vector3d::Zero();        ///< the seen end of its occlusion line (P_b1 or P_b2)
  Eigen::Vector3d other_end_m = Eigen::Vector3d::Zero();      ///< the other end of the occlusion line (a silhouette's: at max range)
  Eigen::Vector3d sensor_origin_m = Eigen::Vector3d::Zero();  ///< where the scan was taken from
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();           ///< unit, set by estimate_normals()
  bool normal_from_pca = false;      ///< false: fallback direction (too few neighbours)
  std::uint8_t misses = 0;           ///< scans that should have seen it (by the search's predicates) and hit just in front of it or returned nothing
};

struct TargetSettings {
  double min_jump_m = 0.03;          ///< neighbouring ranges differing by more than max(this, relative_jump * near range) are a discontinuity, m
  double relative_jump = 0.03;       ///< relative part of the jump threshold (range noise grows with range)
  double offset_m = 0.01;            ///< distance of a target from the seen end of its occlusion line, m
  double max_offset_fraction = 0.25; ///< ... but at most this fraction of the line's length
  bool diagonal_neighbours = false;  ///< also compare diagonal pixel pairs (8- instead of 4-neighbourhood)
  /// A return next to a pixel with no return (+Inf) is an occluding edge too and gives a P_t1: an
  /// object against empty space has no range jump at its outline, so without these the paper's
  /// method runs out of targets on a lone object (free flyer, bunny: 4 of 10 seeds ended early).
  /// Off by default: in the arm loop they cost 3 points of coverage at 40 views (services/nbv/README.md);
  /// the free flyer turns them on.
  bool silhouette_targets = false;
  /// ... also across up to this many invalid (NaN) pixels between the return and the empty one, px:
  /// the sensor returns nothing from surface seen beyond its breakdown angle, and a smooth object's
  /// outline is seen at grazing incidence, so its last returns are often 1-2 pixels inside it.
  int silhouette_gap_px = 2;
  double spacing_m = 0.015;          ///< at most one target of each kind per cell of this size, m
  double seen_radius_m = 0.01;       ///< a later scan's hit this close to a target means it has been seen, m
  std::size_t max_targets = 20000;   ///< the set keeps at most this many (new ones dropped beyond)
  int max_misses = 2;                ///< a target is dropped after this many missed scans (0: never); see TargetSet::add_scan
  double near_occluder_m = 0.03;     ///< a hit this far or less in front of a target counts as a miss, not as an occluder, m
  /// The coverage estimate gives up a frontier voxel after this many scans looked at it and left it
  /// unknown, by the same evidence as a target's miss (0: never); see nbv::FrontierLooks.
  int frontier_max_misses = 2;

  Expected<void> validate() const;
};

struct ExtractionStats {
  std::size_t discontinuities = 0;   ///< pixel pairs with a jump (two targets each)
  std::size_t silhouettes = 0;       ///< returns next to empty space (one target each), see TargetSettings::silhouette_targets
  std::size_t outside_roi = 0;       ///< targets dropped outside the region of interest
  std::size_t duplicates = 0;        ///< dropped: a target of the same kind already in its cell
  std::size_t added = 0;
  std::size_t removed_seen = 0;      ///< earlier targets this scan saw
  std::size_t in_view = 0;           ///< earlier targets (with normals) the scan's pose should have seen
  std::size_t seen_through = 0;      ///< ... removed: the ray through the target returned from beyond it
  std::size_t missed = 0;            ///< ... a hit just in front (within near_occluder_m) or no return: a miss
  std::size_t removed_missed = 0;    ///< ... removed after max_misses misses
  std::size_t over_capacity = 0;
};

/// Targets of one image (not deduplicated), using `T_world_sensor` (e.g. the registered pose).
/// Rejects an invalid image or pose.
Expected<std::vector<Target>> extract_targets(const sensor_model::RangeImage& image, const sensor_model::RayTable& rays,
                                              const geometry::Pose& T_world_sensor, const Eigen::AlignedBox3d& roi,
                                              const TargetSettings& settings, ExtractionStats* stats = nullptr);

/// The targets still to be scanned, updated as scans arrive.
class TargetSet {
 public:
  /// Throws ConfigError on invalid settings or an empty ROI.
  TargetSet(const TargetSettings& settings, const Eigen::AlignedBox3d& roi);

  /// One new scan at T_world_sensor: removes the targets whose surface it saw (a hit within
  /// seen_radius_m), then weighs the scan's evidence on the targets its pose should have seen
  /// (see `weigh_evidence`), then adds its own targets (one per kind and spacing cell).
  Expected<ExtractionStats> add_scan(const sensor_model::RangeImage& image, const sensor_model::RayTable& rays,
                                     const geometry::Pose& T_world_sensor);
  /// Removes targets within seen_radius_m of any of `hits` (world). Returns how many.
  std::size_t remove_seen(std::span<const Eigen::Vector3f> hits);
  /// For each target with a normal whose observation cone, range and the image's cone hold the
  /// scan (the search's predicates, so the search counted this view for it): the pixel on its ray
  /// returned from beyond it -> removed (the space there is seen free); a return just in front of it
  /// (within near_occluder_m: the target lies behind surface that is already modelled, which the
  /// search's occlusion clearance ignores) or no return -> one miss, and removed at max_misses
  /// (views that keep promising it never deliver it). A farther occluder is new geometry the map
  /// now holds: no miss.
  void weigh_evidence(const sensor_model::RangeImage& image, const geometry::Pose& T_world_sensor,
                      ExtractionStats& stats);
  /// Removes targets with no unknown voxel left in their 3x3x3 voxel neighbourhood: the space they
  /// stand for has been observed (free or occupied). Returns how many.
  std::size_t prune_resolved(const map::OccupancyMap& map);

  const std::vector<Target>& targets() const { return targets_; }
  std::vector<Target>& mutable_targets() { return targets_; }
  std::size_t size() const { return targets_.size(); }
  const Eigen::AlignedBox3d& roi() const { return roi_; }
  const TargetSettings& settings() const { return settings_; }
  void clear();

 private:
  std::uint64_t cell_key(const Eigen::Vector3d& p, TargetKind kind) const;
  void rebuild_cells();

  TargetSettings settings_;
  Eigen::AlignedBox3d roi_;
  std::vector<Target> targets_;
  std::unordered_map<std::uint64_t, std::uint32_t> cells_;  // cell key -> count of targets in it
  std::uint64_t next_id_ = 1;
};

}  // namespace vantage::nbv
