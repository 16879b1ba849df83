#pragma once
// Occlusion tests for ranging rays. OcclusionGrid is the fast one the search uses: a snapshot of
// the map as one bit per voxel ("blocks the ray") laid out brick-major (an 8^3 brick is one
// 64-byte cache line) plus a per-brick flag, so a ray walks bricks and only descends to voxels in
// bricks that hold a blocking voxel. ReferenceOcclusion is a plain voxel-by-voxel walk over the
// dense states for the brute-force reference.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "vantage/map/grid.hpp"

namespace vantage::map {
class OccupancyMap;
}

namespace vantage::nbv {

/// What blocks a ranging ray.
struct OcclusionSettings {
  bool unknown_blocks = false;       ///< unknown voxels (and leaving the grid) block like occupied ones
  double target_clearance_m = 0.015; ///< the ray starts this far from the target (it lies on a surface), m
};

class OcclusionGrid {
 public:
  static constexpr int kBrick = 8;

  OcclusionGrid() = default;
  /// `states` holds one map::Occupancy value per voxel in the grid's linear index order.
  OcclusionGrid(const map::GridSpec& spec, std::span<const std::uint8_t> states, bool unknown_blocks);
  static OcclusionGrid from_map(const map::OccupancyMap& map, bool unknown_blocks);

  const map::GridSpec& spec() const { return spec_; }
  bool unknown_blocks() const { return unknown_blocks_; }
  bool empty() const { return brick_flag_.empty(); }
  std::size_t blocking_voxels() const { return blocking_voxels_; }

  /// True when the segment a-b touches a blocking voxel (every voxel it passes through, both end
  /// voxels included; the part outside the grid blocks iff unknown_blocks). Thread-safe.
  bool blocked(const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world) const;

 private:
  bool blocking(int x, int y, int z) const;
  bool walk_brick(const Eigen::Vector3d& p0, const Eigen::Vector3d& d, const Eigen::Vector3d& inv, double t0,
                  double t1, const Eigen::Vector3i& brick, std::size_t brick_index) const;

  map::GridSpec spec_;
  bool unknown_blocks_ = false;
  Eigen::Vector3i nb_{0, 0, 0};            // bricks per axis
  std::vector<std::uint8_t> brick_flag_;   // brick holds a blocking voxel
  std::vector<std::uint8_t> brick_dist_;   // chessboard distance in bricks to the nearest flagged brick (0 = flagged)
  std::vector<std::uint64_t> bits_;        // 8 words per brick
  std::size_t blocking_voxels_ = 0;
};

/// Voxel-by-voxel Amanatides-Woo walk over the dense states (no bricks, no shortcuts).
class ReferenceOcclusion {
 public:
  ReferenceOcclusion(const map::GridSpec& spec, std::span<const std::uint8_t> states, bool unknown_blocks)
      : spec_(spec), states_(states), unknown_blocks_(unknown_blocks) {}
  bool blocked(const Eigen::Vector3d& a_world, const Eigen::Vector3d& b_world) const;

 private:
  map::GridSpec spec_;
  std::span<const std::uint8_t> states_;
  bool unknown_blocks_;
};

}  // namespace vantage::nbv
