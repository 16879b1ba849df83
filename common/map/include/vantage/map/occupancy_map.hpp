#pragma once
// The three-state workspace map W that replicas hold and planners query: one byte per voxel plus
// a per-brick (8^3) count of occupied and unknown voxels, kept exact on every change, so that
// volume queries skip wholly free bricks and the common "far from everything" case costs a few
// brick reads. Outside the grid is unknown. Const queries are thread-safe; apply() and the
// loaders must not run concurrently with queries.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"
#include "vantage/map/grid.hpp"
#include "vantage/map/map_delta.hpp"
#include "vantage/sensor_model/range_image.hpp"

namespace vantage::map {

/// How volume and segment queries treat unknown space.
struct QueryOptions {
  /// Return kUnknown at the first unknown voxel instead of searching on for an occupied one.
  /// Use it when unknown is as blocking as occupied for the caller (motion validity).
  bool stop_at_unknown = false;
};

/// Exploration-gain ray casting settings.
struct VisibilityOptions {
  int ray_stride = 4;          ///< use every ray_stride-th pixel in u and in v
  double max_range_m = -1.0;   ///< cast up to this range; <= 0 uses the sensor's max_range_m
  /// Bodies that are not in the map but block the view (the robot's own links: the real scan
  /// stops at them); a ray ends where it enters the first one.
  std::span<const Sphere> occluders;
};

/// Weights of the voxels a planner wants to see, over a box of the grid (keys lo .. lo+dims-1,
/// x fastest); voxels outside the box weigh nothing.
struct VoxelWeights {
  Eigen::Vector3i lo{0, 0, 0};
  Eigen::Vector3i dims{0, 0, 0};
  std::vector<float> weight;
  /// Index into `weight` of a grid key inside the box.
  std::size_t offset(const Eigen::Vector3i& key) const {
    const Eigen::Vector3i k = key - lo;
    return static_cast<std::size_t>(k.x()) + static_cast<std::size_t>(dims.x()) * (static_cast<std::size_t>(k.y()) + static_cast<std::size_t>(dims.y()) * static_cast<std::size_t>(k.z()));
  }
  float at(const Eigen::Vector3i& key) const {
    const Eigen::Vector3i k = key - lo;
    if ((k.array() < 0).any() || (k.array() >= dims.array()).any()) return 0.0f;
    return weight[offset(key)];
  }
};

struct WeightedVisibility {
  double gain = 0.0;               ///< sum of the weights of the distinct unknown voxels seen
  std::size_t unknown_seen = 0;    ///< distinct unknown voxels seen
  std::size_t weighted_seen = 0;   ///< of them, those with a weight > 0
};

class OccupancyMap {
 public:
  static constexpr int kBrick = 8;  ///< brick edge in voxels for the summary counts

  explicit OccupancyMap(const GridSpec& spec = {});

  const GridSpec& spec() const { return spec_; }
  std::uint64_t version() const { return version_; }

  // --- voxel state -------------------------------------------------------------------------
  Occupancy at(const Eigen::Vector3d& p_world) const;
  Occupancy at_key(const Eigen::Vector3i& key) const;          ///< kUnknown outside the grid
  Occupancy at_index(std::uint32_t index) const { return static_cast<Occupancy>(state_[index]); }
  std::size_t count(Occupancy state) const;                    ///< number of voxels in `state`
  /// Raw states (Occupancy values), linear index order; for tests, export and fast scans.
  std::span<const std::uint8_t> states() const { return state_; }

  // --- planner queries (worst state touched; outside the grid counts as unknown) -----------
  /// Voxels the segment a-b passes through (exact 3-D DDA, both end voxels included).
  VolumeStatus segment(const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world,
                       const QueryOptions& options = {}) const;
  /// Voxels whose cube intersects any of the spheres (conservative: a touch counts).
  VolumeStatus spheres(std::span<const Sphere> spheres, const QueryOptions& options = {}) const;
  VolumeStatus sphere(const Sphere& s, const QueryOptions& options = {}) const {
    return spheres(std::span<const Sphere>(&s, 1), options);
  }
  /// Appends to `indices` (linear, GridSpec::index) the unknown voxels inside the grid whose cube
  /// intersects the sphere (the test of spheres(), voxel by voxel; in brick order, unsorted).
  void unknown_voxels(const Sphere& s, std::vector<std::uint32_t>& indices) const;
  /// Voxels whose cube may intersect the oriented box T_world_box * [-h, h] (separating-axis test
  /// on the box's and the grid's axes: conservative, never misses a touching voxel).
  VolumeStatus box(const geometry::Pose& T_world_box, const Eigen::Vector3d& half_extents_m,
                   const QueryOptions& options = {}) const;
  /// Distinct unknown voxels seen by the sensor at T_world_sensor: rays (every stride-th pixel)
  /// from the sensor origin through unknown and free space, stopped by the first occupied voxel,
  /// the grid boundary, or the range. The exploration gain of a view.
  std::size_t count_unknown_visible(const geometry::Pose& T_world_sensor, const sensor_model::RayTable& rays,
                                    const VisibilityOptions& options = {}) const;
  std::size_t count_unknown_visible(const geometry::Pose& T_world_sensor, const sensor_model::SensorSpec& spec,
                                    int ray_stride) const;
  /// The same rays, each distinct unknown voxel seen adding its weight: the gain of a view that
  /// should resolve particular voxels (those holding back the planner's goals).
  WeightedVisibility weighted_unknown_visible(const geometry::Pose& T_world_sensor, const sensor_model::RayTable& rays,
                                              const VisibilityOptions& options, const VoxelWeights& weights) const;

  // --- versioned updates ------------------------------------------------------------------
  /// Applies a delta. Refuses (map unchanged) a delta whose base_version != version(), or whose
  /// indices are out of range / unsorted / states invalid. The caller resyncs from a snapshot.
  Expected<void> apply(const MapDelta& delta);
  /// Whole map (spec, version, states), 2 bits per voxel, zstd compressed.
  std::vector<std::uint8_t> encode_snapshot(int zstd_level = 3) const;
  /// Most voxels a snapshot may hold (512^3, 8 times the default grid: ~170 MB decoded), so that a
  /// few bytes declaring a grid of 2^32 voxels are refused before anything is allocated.
  static constexpr std::size_t kMaxSnapshotVoxels = std::size_t{1} << 27;
  /// Replaces this map (spec included) by a snapshot; on error the map is unchanged.
  Expected<void> load_snapshot(std::span<const std::uint8_t> bytes);
  static Expected<OccupancyMap> from_snapshot(std::span<const std::uint8_t> bytes);

  /// Same spec and the same state in every voxel (versions not compared).
  bool same_states(const OccupancyMap& other) const;
  /// Number of voxels whose state differs (grids must have the same spec, else voxel_count()).
  std::size_t count_differences(const OccupancyMap& other) const;

  // --- writer side (ProbabilisticMap, loaders) ---------------------------------------------
  /// Sets one voxel's state, keeping the brick counts exact. No version change.
  void set_state(std::uint32_t index, Occupancy state);
  /// As set_state(index, state) for a caller that knows the voxel's brick, brick_index(x / kBrick,
  /// y / kBrick, z / kBrick) (bulk updates walk brick by brick).
  void set_state(std::uint32_t index, std::uint32_t brick, Occupancy state) {
    const auto s = static_cast<std::uint8_t>(state);
    const std::uint8_t old = state_[index];
    if (old == s) return;
    state_[index] = s;
    BrickCounts& b = bricks_[brick];
    constexpr auto kOcc = static_cast<std::uint8_t>(Occupancy::kOccupied), kUnk = static_cast<std::uint8_t>(Occupancy::kUnknown);
    b.occupied = static_cast<std::uint16_t>(b.occupied + (s == kOcc) - (old == kOcc));
    b.unknown = static_cast<std::uint16_t>(b.unknown + (s == kUnk) - (old == kUnk));
  }
  /// Sets the states of the 8 voxels from `index` (a multiple of 8, all in summary brick `brick`,
  /// index + 8 <= voxel_count()) whose bit k in `select` is set to byte k of `states` (memory
  /// order: byte k = voxel index + k on little-endian hosts), keeping the brick counts exact.
  void set_row_states(std::uint32_t index, std::uint32_t brick, std::uint64_t states, std::uint32_t select);
  /// Index of the summary brick (bx, by, bz) (brick keys, kBrick voxels per edge).
  std::uint32_t brick_index(int bx, int by, int bz) const {
    return static_cast<std::uint32_t>(bx + brick_dims_.x() * (by + brick_dims_.y() * bz));
  }
  void set_version(std::uint64_t version) { version_ = version; }
  /// Rebuilds the brick counts from the states (after bulk writes through set_state they are
  /// already exact; this is for loaders).
  void rebuild_summary();
  /// Whether the brick counts equal counts recomputed from the states (tests of bulk writers).
  bool summary_consistent() const;

 private:
  template <typename OnUnknown>
  void visit_unknown_visible(const geometry::Pose& T_world_sensor, const sensor_model::RayTable& rays,
                             const VisibilityOptions& options, OnUnknown&& on_unknown) const;
  struct BrickCounts {
    std::uint16_t occupied = 0;
    std::uint16_t unknown = 0;
  };
  std::uint32_t brick_of(const Eigen::Vector3i& key) const;
  std::uint32_t brick_of_index(std::uint32_t index) const;
  template <typename VoxelTest>
  VolumeStatus scan_region(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, bool outside,
                           const QueryOptions& options, VoxelTest&& touches) const;

  GridSpec spec_;
  int shift_x_ = -1, shift_xy_ = -1;  // log2 of dims.x and dims.x*dims.y when powers of two (fast key)
  std::uint64_t version_ = 0;
  std::vector<std::uint8_t> state_;   // Occupancy per voxel
  Eigen::Vector3i brick_dims_;
  std::vector<BrickCounts> bricks_;
};

}  // namespace vantage::map
