#pragma once
// The object model S: surface points inside the region of interest, fused on a voxel grid, with
// PCA normals and an observation count per point. Versioned: each fused scan increments the
// version and records which points changed, so a ModelUpdate carries only those.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vantage/core/error.hpp"

namespace vantage::registration {

/// Axis-aligned box in the world frame.
struct Aabb {
  Eigen::Vector3d min_m{-1.0, -1.0, -1.0};  ///< lower corner
  Eigen::Vector3d max_m{1.0, 1.0, 1.0};     ///< upper corner

  bool contains(const Eigen::Vector3d& p) const {
    return (p.array() >= min_m.array()).all() && (p.array() <= max_m.array()).all();
  }
  /// The box grown by `margin_m` on every side.
  Aabb grown(double margin_m) const {
    return {min_m - Eigen::Vector3d::Constant(margin_m), max_m + Eigen::Vector3d::Constant(margin_m)};
  }
  bool valid() const { return min_m.allFinite() && max_m.allFinite() && (min_m.array() < max_m.array()).all(); }
};

struct ModelSettings {
  Aabb roi;                        ///< region of interest (world); points outside are not fused
  double voxel_m = 0.003;          ///< fusion voxel edge; one model point per occupied voxel
  double normal_radius_m = 0.008;  ///< neighbourhood radius of the surface fit (normals, positions)
  int threads = 2;                 ///< OpenMP threads for the surface fit
  int min_normal_neighbours = 5;   ///< fewer neighbours leave the normal invalid (zero)
  /// Move each voxel centroid along its normal onto a quadratic fitted to its neighbourhood
  /// (moving least squares): removes most of the range noise across the surface (the URG-04LX
  /// has sigma ~3 mm) without the inward bias of a plane on curved parts.
  bool project_to_surface = true;
  /// A point is on the rim when its neighbourhood mean lies farther than this fraction of
  /// normal_radius_m from it, across the surface.
  double boundary_offset_fraction = 0.3;

  /// Returns an error naming the bad field.
  Expected<void> validate() const;
};

/// One point of the model, in the world frame.
struct ModelPoint {
  Eigen::Vector3f position_m = Eigen::Vector3f::Zero();  ///< on the local surface plane
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();      ///< unit, towards the sensors that saw it; zero if unknown
  std::uint32_t observations = 0;                        ///< scan returns fused into this voxel
  std::uint32_t id = 0;                                  ///< stable index: never reused or reordered
  /// On the rim of the observed surface (its neighbourhood lies to one side): ICP ignores such
  /// points, since a scan's points beyond the rim would otherwise pull towards it.
  bool boundary = false;
};

/// What one fusion changed: the points created or modified, in id order.
struct ModelUpdate {
  std::uint64_t base_version = 0;  ///< version before the fusion
  std::uint64_t new_version = 0;   ///< version after (base + 1)
  std::vector<ModelPoint> changed;
  std::size_t created = 0;         ///< how many of `changed` are new points
};

/// Nearest model point found by `nearest`.
struct Neighbour {
  std::uint32_t id = 0;
  float distance_sq_m2 = 0.0f;
};

class ObjectModel {
 public:
  explicit ObjectModel(const ModelSettings& settings);
  ~ObjectModel();
  ObjectModel(ObjectModel&&) noexcept;
  ObjectModel& operator=(ObjectModel&&) noexcept;
  ObjectModel(const ObjectModel&) = delete;
  ObjectModel& operator=(const ObjectModel&) = delete;

  const ModelSettings& settings() const { return settings_; }
  std::uint64_t version() const { return version_; }
  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  /// All points, indexed by id.
  std::span<const ModelPoint> points() const { return points_; }

  /// Fuses world-frame points seen from `sensor_origin_m`; points outside the ROI are skipped.
  /// Increments the version (also when nothing fell inside the ROI) and returns what changed.
  const ModelUpdate& fuse(std::span<const Eigen::Vector3f> points_world, const Eigen::Vector3d& sensor_origin_m);
  const ModelUpdate& last_update() const { return last_update_; }

  /// Nearest point (by fitted position) within `max_distance_m`, if any. Thread-safe (const).
  bool nearest(const Eigen::Vector3f& query_m, float max_distance_m, Neighbour& out) const;

  /// Binary save and load (the node's periodic checkpoint). Load checks magic, sizes and values.
  Expected<void> save(const std::filesystem::path& file) const;
  static Expected<ObjectModel> load(const std::filesystem::path& file, const ModelSettings& settings);

 private:
  struct Index;
  void rebuild_index();
  void refresh_surface(std::span<const std::uint32_t> touched);

  ModelSettings settings_;
  std::uint64_t version_ = 0;
  std::vector<ModelPoint> points_;
  // Per point: running sums of the raw returns (double for many observations) and of the unit
  // directions towards the sensor (to orient normals).
  std::vector<Eigen::Vector3d> sum_m_;
  std::vector<Eigen::Vector3f> view_sum_;
  std::unique_ptr<Index> index_;  // voxel key -> id, kd-tree over raw centroids
  ModelUpdate last_update_;
};

/// Outliers in the model's output: points seen by at most `max_observations` returns with fewer
/// than `min_neighbours` other points within `radius_m` (stray returns at depth edges, fused
/// where no surface is). They would make the model's mean error larger than its 95th percentile.
struct OutlierSettings {
  double radius_m = 0.009;             ///< three fusion voxels
  std::uint32_t max_observations = 1;  ///< points seen more often are kept whatever their neighbours
  std::size_t min_neighbours = 2;
};
/// The points less the outliers, in their order; `removed` (when given) counts those left out.
std::vector<ModelPoint> without_outliers(std::span<const ModelPoint> points, const OutlierSettings& settings,
                                         std::size_t* removed = nullptr);

}  // namespace vantage::registration
