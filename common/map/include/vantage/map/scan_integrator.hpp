#pragma once
// Integrates range images into the ProbabilisticMap. Near the sensor, neighbouring rays run
// through the same voxels, so free space is traced over a quadtree of pixel tiles: a tile whose
// rays lie within `bundle_width_voxels` of each other (close to the sensor) is traced once, along
// one of its own rays and only up to its shortest range; farther out it splits into its four
// children, down to single rays, and single rays that end in an endpoint voxel already traced are
// skipped. Every traced segment lies on a real ray within its range, so the free set is a subset
// of what an exact per-ray traversal marks and no voxel the exact method calls occupied is
// called free. Each touched voxel is updated once per scan and the voxels whose state changed
// come out as a sorted MapDelta. Independent of kinematics: the caller passes robot spheres.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/map/grid.hpp"
#include "vantage/map/map_delta.hpp"
#include "vantage/map/probabilistic_map.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::map {

struct IntegratorSettings {
  double max_range_m = 3.0;          ///< finite returns beyond it and +Inf clear free space up to it, m
  bool clear_no_return = true;       ///< +Inf (no return) clears free space up to max_range_m
  /// A pixel tile is traced as one ray while its lateral spread is below this many voxels; 0
  /// traces every ray in full (the exact method, slow).
  double bundle_width_voxels = 1.0;
  bool dedup_endpoints = true;       ///< single rays ending in an already traced endpoint voxel are skipped
  /// Segments are traced from their far end back and stop after this many consecutive voxels
  /// neighbouring rays already cleared (0 = trace every segment in full).
  int stop_after_cleared = 0;
  /// A sensor origin farther than this outside the grid's box is rejected as a bad pose, m.
  double max_origin_outside_m = 1.0;
  int threads = 2;                   ///< worker threads for tracing and updating (1 or 2); same result either way
  /// Rays walked side by side: up to 8 (AVX-512F) or 4 (AVX2) as the CPU has them, 1 = scalar;
  /// same result either way.
  int simd_lanes = 8;
};

/// What one integration did, for the status topic and the benchmarks.
struct ScanStats {
  std::uint64_t base_version = 0;
  std::uint64_t new_version = 0;
  std::size_t rays_used = 0;            ///< pixels that produced a ray (hit, self hit or clear)
  std::size_t rays_self = 0;            ///< returns inside a robot sphere (not mapped as obstacles)
  std::size_t endpoints_distinct = 0;   ///< distinct occupied endpoint voxels
  std::size_t rays_traced = 0;          ///< ray segments traced (tile bundles and single rays)
  std::size_t ray_steps = 0;            ///< voxel steps walked while tracing
  std::size_t free_distinct = 0;        ///< distinct voxels given a miss
  std::size_t changed = 0;              ///< voxels whose three-state value changed
  double trace_ms = 0.0;                ///< endpoint dedup and ray tracing
  double update_ms = 0.0;               ///< log-odds update and delta extraction
  double total_ms = 0.0;
};

struct IntegrationResult {
  MapDelta delta;
  ScanStats stats;
};

class ScanIntegrator {
 public:
  explicit ScanIntegrator(const IntegratorSettings& settings = {});
  ~ScanIntegrator();
  ScanIntegrator(ScanIntegrator&&) noexcept;
  ScanIntegrator& operator=(ScanIntegrator&&) noexcept;

  const IntegratorSettings& settings() const { return settings_; }

  /// Integrates one scan taken at image.T_world_sensor (or at `T_world_sensor` when given, e.g. a
  /// registration-corrected pose). `robot_spheres` (world frame, padded) are the robot's links:
  /// returns inside them are not obstacles. Rejects, with the map unchanged: wrong array length,
  /// invalid spec, non-finite or non-rigid pose, origin far outside the grid.
  Expected<IntegrationResult> integrate(ProbabilisticMap& map, const sensor_model::RangeImage& image,
                                        std::span<const Sphere> robot_spheres = {});
  Expected<IntegrationResult> integrate(ProbabilisticMap& map, const sensor_model::RangeImage& image,
                                        const geometry::Pose& T_world_sensor,
                                        std::span<const Sphere> robot_spheres = {});

  /// Marks the voxels whose centre lies inside any sphere as observed free (a miss each): the
  /// robot's own volume at its start is free of obstacles. With `above`, only voxels wholly on the
  /// side of the plane its normal points to (the robot stands on its mounting surface: nothing
  /// below it is free). One version step, like a scan.
  struct HalfSpace {
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit
  };
  Expected<IntegrationResult> seed_free(ProbabilisticMap& map, std::span<const Sphere> spheres,
                                        const std::optional<HalfSpace>& above = std::nullopt);

 private:
  struct Impl;
  IntegratorSettings settings_;
  std::unique_ptr<Impl> impl_;
};

/// Reference for tests and benchmarks: every ray traced in full with Amanatides-Woo from the
/// sensor origin (no deduplication), endpoint hit wins over traversal. Returns the distinct hit
/// and miss voxel indices (ascending), in the same conventions as ScanIntegrator.
struct ExactTouched {
  std::vector<std::uint32_t> hits;
  std::vector<std::uint32_t> misses;  ///< excluding hits
  std::size_t ray_steps = 0;
};
ExactTouched exact_touched(const GridSpec& spec, const sensor_model::RangeImage& image,
                           const sensor_model::RayTable& rays, const IntegratorSettings& settings,
                           std::span<const Sphere> robot_spheres = {});

}  // namespace vantage::map
