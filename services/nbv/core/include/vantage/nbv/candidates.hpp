#pragma once
// From viewpoint scores to the answer: the overlap of a candidate view with the already-modelled
// surface (registration needs it), and the sorted top-K candidates with full sensor poses.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "vantage/geometry/geometry.hpp"
#include "vantage/nbv/viewpoint_space.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::nbv {

struct OverlapSettings {
  double min_fraction = 0.05;  ///< a candidate's image must show modelled surface in at least this fraction of its bins
  int image_bins = 32;         ///< angular bins across the cone (per axis) of the coverage estimate
  double voxel_m = 0.005;      ///< model points thinned to one per voxel of this size, m
};

/// Estimates the fraction of a view's image that would land on modelled surface: model points and
/// targets (the unseen surface) inside the view cone and range are projected into angular bins
/// with a depth buffer; a bin counts when its nearest content is a model point, so modelled
/// surface hidden behind unseen surface does not count (the cheap part of occlusion).
class OverlapEvaluator {
 public:
  OverlapEvaluator(std::span<const Eigen::Vector3f> model_points, std::span<const Eigen::Vector3d> targets,
                   const sensor_model::SensorSpec& spec, const OverlapSettings& settings);
  double fraction(const geometry::Pose& T_world_sensor) const;
  std::size_t model_points() const { return model_count_; }

 private:
  sensor_model::SensorSpec spec_;
  OverlapSettings settings_;
  std::vector<Eigen::Vector3f> points_;  // thinned model points, then targets
  std::size_t model_count_ = 0;
  int cone_bins_ = 0;
};

struct SelectionSettings {
  int top_k = 10;             ///< candidates returned
  int pool = 2000;            ///< at most this many best viewpoints examined for overlap
  int max_per_position = 1;   ///< at most this many candidates share a viewpoint position
  bool require_overlap = true;///< drop candidates below OverlapSettings::min_fraction (else only report)
  int threads = 0;            ///< for the overlap of the candidates (0: all cores; the choice is the same)
  /// No candidate from a position within this distance of known-occupied space: the sensor's body
  /// cannot be there, whatever the arm does (chair: views 1-3 cm above the floor under the seat
  /// headed the lists late in runs, every goal colliding or in the unseen floor). 0: only the
  /// position's own voxel.
  double sensor_clearance_m = 0.04;
  /// > 0: candidates rank by targets seen per unit of sensor motion, count * s / (s + d), with d
  /// the viewpoint's distance from where the sensor is (select_top's `from`) and s this scale;
  /// the views far from the sensor need the arm in space it has not seen yet, so they headed the
  /// lists for tens of exploration scans. 0: by count alone (the paper). m
  double motion_scale_m = 0.0;
};

/// One candidate view. The sensor cone is symmetric about its axis: the roll is free, and the
/// pose carries roll 0 (geometry::look_along); the motion planner may choose any roll.
struct ViewCandidate {
  std::uint32_t viewpoint = 0;
  ViewpointCell cell;
  geometry::Pose T_world_sensor = geometry::Pose::Identity();
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< viewing axis (sensor z), world
  bool roll_free = true;
  std::uint32_t count = 0;        ///< targets seen (the paper's score)
  double score = 0.0;             ///< what the method ranked by (count, or unknown voxels for information gain)
  double overlap_fraction = 0.0;  ///< see OverlapEvaluator
  bool overlap_ok = false;
};

struct SelectionStats {
  std::size_t nonzero_positions = 0;  ///< positions with any viewpoint scoring > 0
  std::size_t examined = 0;           ///< candidates whose overlap was computed
  std::size_t rejected_overlap = 0;
  std::size_t blocked_positions = 0;  ///< enabled positions left out: within sensor_clearance_m of occupied space
  double ms = 0.0;
};

/// Builds a candidate (pose, cell) for viewpoint `v`.
ViewCandidate make_candidate(const ViewpointSpace& space, std::uint32_t v);

/// Viewpoint positions within `radius_m` of `position_m` only (views a short sensor motion reaches).
struct NearFilter {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
  bool keeps(const Eigen::Vector3d& p) const { return (p - position_m).norm() <= radius_m; }
};

/// The best viewpoints by `counts` (size space.size()): per position its best `max_per_position`
/// orientations (ties broken towards the ROI centre), sorted by count, then overlap-checked in
/// order until top_k pass. `overlap` may be null (overlap not checked, reported as 0). With
/// `positions` (one flag per position), only the flagged ones; else every enabled one. With
/// `from` (the sensor's position) and settings.motion_scale_m > 0, ranked per unit of motion.
std::vector<ViewCandidate> select_top(const ViewpointSpace& space, std::span<const std::uint32_t> counts,
                                      const OverlapEvaluator* overlap, const OverlapSettings& overlap_settings,
                                      const SelectionSettings& settings, SelectionStats* stats = nullptr,
                                      std::span<const std::uint8_t> positions = {},
                                      const std::optional<Eigen::Vector3d>& from = std::nullopt);

}  // namespace vantage::nbv
