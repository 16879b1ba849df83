#pragma once
// One entry point for the node and the comparison harness: the paper's target-cone search or a
// baseline (random views; volumetric information gain after Vasquez-Gomez et al. 2014 and
// Delmerico et al. 2018), all over the same viewpoint space, all answering with ViewCandidates.

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/core/view_method.hpp"
#include "vantage/nbv/candidates.hpp"
#include "vantage/nbv/normals.hpp"
#include "vantage/nbv/occlusion.hpp"
#include "vantage/nbv/search.hpp"
#include "vantage/nbv/targets.hpp"
#include "vantage/nbv/viewpoint_space.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::map {
class OccupancyMap;
}

namespace vantage::nbv {

/// The view planner: paper, volumetric or random (vantage/core/view_method.hpp, parsed there).
using Method = vantage::ViewMethod;
using vantage::to_string;

struct BaselineSettings {
  std::uint64_t seed = 1;        ///< random generator seed (mixed with the request's sequence)
  int sample_count = 500;        ///< viewpoints scored by information gain (each casts (w/stride)*(h/stride) rays)
  int ray_stride = 8;            ///< information gain: every ray_stride-th pixel in u and v
};

struct PlannerSettings {
  Method method = Method::kPaper;
  ViewpointSpaceSettings space;
  SearchSettings search;          ///< fov/ranges/breakdown are overwritten from the sensor spec
  NormalSettings normals;
  OverlapSettings overlap;
  SelectionSettings selection;
  BaselineSettings baseline;
};

struct PlanInput {
  std::span<Target> targets;                    ///< normals are (re)estimated in place
  const map::OccupancyMap* map = nullptr;       ///< occlusion and information gain; null = none
  std::span<const Eigen::Vector3f> model_points;///< the object model S
  std::uint64_t sequence = 0;                   ///< mixed into the baselines' seed
  /// Targets with normals given by the caller (a request may carry them): used instead of
  /// `targets` when non-empty, normals taken as they are.
  std::span<const SearchTarget> given_targets;
  std::optional<NearFilter> near;               ///< candidates from these positions only
  /// Where the sensor is (its last scan's position): with SelectionSettings::motion_scale_m > 0
  /// the paper's candidates rank per unit of motion from here.
  std::optional<Eigen::Vector3d> sensor_position_m;
};

struct PlanResult {
  Method method = Method::kPaper;
  std::vector<ViewCandidate> candidates;   ///< best first
  std::size_t targets_used = 0;
  NormalStats normals;
  SearchStats search;                      ///< information gain: total_ms is its samples' ray casts
  SelectionStats selection;                ///< the baselines: ms is their overlap evaluator and checks
  double normals_ms = 0.0;
  double grid_ms = 0.0;                    ///< occlusion grid rebuild (0 when cached)
  double total_ms = 0.0;
};

class NbvPlanner {
 public:
  /// The viewpoint space is centred on `roi_center_m`. Throws ConfigError on bad settings.
  NbvPlanner(const Eigen::Vector3d& roi_center_m, const sensor_model::SensorSpec& sensor, const PlannerSettings& settings);
  ~NbvPlanner();

  const ViewpointSpace& space() const { return *space_; }
  const PlannerSettings& settings() const { return settings_; }
  /// Disable positions outside `box` (e.g. the workspace, or above the table only).
  /// Candidates returned per plan (>= 1).
  void set_top_k(int top_k) { settings_.selection.top_k = top_k; }
  void restrict_positions(const Eigen::AlignedBox3d& box) {
    space_->restrict_positions(box);
    search_cache_.valid = false;
  }
  std::uint32_t restrict_positions(const std::function<bool(const geometry::Pose&)>& keep) {
    search_cache_.valid = false;
    return space_->restrict_positions(keep);
  }

  /// Rejects non-finite targets or model points (kInvalidArgument, with the index).
  Expected<PlanResult> plan(const PlanInput& input, Method method);
  Expected<PlanResult> plan(const PlanInput& input) { return plan(input, settings_.method); }

 private:
  Expected<PlanResult> plan_targets(const PlanInput& input, PlanResult result);
  Expected<PlanResult> plan_random(const PlanInput& input, PlanResult result);
  Expected<PlanResult> plan_information_gain(const PlanInput& input, PlanResult result);
  const OcclusionGrid* grid_for(const map::OccupancyMap* map, double& ms);
  std::vector<std::uint32_t> views_at_center(std::uint32_t position) const;
  /// Per position, whether a candidate may come from it: enabled, within input.near when given,
  /// and clear of known-occupied space (SelectionSettings::sensor_clearance_m); counts the last
  /// ones left out in `stats`.
  std::vector<std::uint8_t> candidate_positions(const PlanInput& input, SelectionStats& stats) const;
  /// The baselines' positions: those flagged by candidate_positions, as indices.
  std::vector<std::uint32_t> enabled_positions(const PlanInput& input, SelectionStats& stats) const;
  /// Fills each candidate's target count (the paper's score) for the baselines, so methods compare.
  void count_targets(const PlanInput& input, std::vector<ViewCandidate>& candidates, PlanResult& result);

  PlannerSettings settings_;
  sensor_model::SensorSpec sensor_;
  std::unique_ptr<ViewpointSpace> space_;
  std::unique_ptr<NbvSearch> search_;
  std::unique_ptr<sensor_model::RayTable> rays_;
  OcclusionGrid grid_;
  std::uint64_t grid_version_ = 0;
  const map::OccupancyMap* grid_map_ = nullptr;
  bool grid_valid_ = false;
  std::vector<std::uint32_t> counts_;
  // The last target-cone search, for a request on the same inputs (the coordinator's near-view
  // request, which differs only in the selection): counts_ then still holds its result.
  struct SearchCache {
    bool valid = false;
    std::uint64_t key = 0;                 // hash of targets, given targets, model points, map version
    std::vector<SearchTarget> targets;     // with their estimated normals
    std::vector<std::pair<Eigen::Vector3d, bool>> normals;  // per input target: normal, from PCA
    NormalStats normal_stats;
    SearchStats stats;
  } search_cache_;
};

}  // namespace vantage::nbv
