#pragma once
// The voxel grid of the imaging workspace: its geometry, the three voxel states, and the small
// value types the map queries take. Eigen only, so that any library may include it cheaply
// (kinematics returns robot spheres as map::Sphere).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>

#include <Eigen/Core>

namespace vantage::map {

/// State of one voxel as replicas hold it and planners read it. Outside the grid is kUnknown.
enum class Occupancy : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

/// Worst state a query volume touches, ordered so that std::max gives the worse of two.
enum class VolumeStatus : std::uint8_t {
  kFree = 0,      ///< every voxel touched is known free
  kUnknown = 1,   ///< touches unknown voxels (or leaves the grid), no occupied one
  kOccupied = 2,  ///< touches at least one occupied voxel
};

inline VolumeStatus to_status(Occupancy o) {
  switch (o) {
    case Occupancy::kFree: return VolumeStatus::kFree;
    case Occupancy::kOccupied: return VolumeStatus::kOccupied;
    case Occupancy::kUnknown: break;
  }
  return VolumeStatus::kUnknown;
}

/// A sphere in the world frame (robot links are padded sphere sets).
struct Sphere {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  ///< centre, world frame, m
  double radius_m = 0.0;                               ///< radius including any padding, m
};

/// Axis-aligned regular grid. Voxel key (i, j, k) covers [origin + key*voxel, origin + (key+1)*voxel).
/// The linear index used by deltas and snapshots is i + dims.x * (j + dims.y * k) (x fastest).
struct GridSpec {
  Eigen::Vector3d origin_m{-1.28, -1.28, 0.0};  ///< world position of the grid's minimum corner, m
  double voxel_m = 0.01;                        ///< voxel edge length, m
  Eigen::Vector3i dims{256, 256, 256};          ///< voxels along x, y, z

  /// Positive finite voxel size, positive dims, fewer than 2^32 voxels.
  bool valid() const {
    if (!(voxel_m > 0.0) || !std::isfinite(voxel_m) || !origin_m.allFinite()) return false;
    if ((dims.array() <= 0).any()) return false;
    return static_cast<double>(dims.x()) * dims.y() * dims.z() < 4294967295.0;
  }
  std::size_t voxel_count() const {
    return static_cast<std::size_t>(dims.x()) * static_cast<std::size_t>(dims.y()) *
           static_cast<std::size_t>(dims.z());
  }
  bool contains(const Eigen::Vector3i& key) const {
    return (key.array() >= 0).all() && (key.array() < dims.array()).all();
  }
  std::uint32_t index(const Eigen::Vector3i& key) const {
    return static_cast<std::uint32_t>(key.x()) +
           static_cast<std::uint32_t>(dims.x()) *
               (static_cast<std::uint32_t>(key.y()) + static_cast<std::uint32_t>(dims.y()) *
                                                          static_cast<std::uint32_t>(key.z()));
  }
  Eigen::Vector3i key(std::uint32_t index) const {
    const auto nx = static_cast<std::uint32_t>(dims.x());
    const auto ny = static_cast<std::uint32_t>(dims.y());
    return {static_cast<int>(index % nx), static_cast<int>((index / nx) % ny),
            static_cast<int>(index / (nx * ny))};
  }
  /// Key of the voxel containing `p_world` (may lie outside the grid: check contains()).
  Eigen::Vector3i key_at(const Eigen::Vector3d& p_world) const {
    const Eigen::Vector3d g = (p_world - origin_m) / voxel_m;
    return {static_cast<int>(std::floor(g.x())), static_cast<int>(std::floor(g.y())),
            static_cast<int>(std::floor(g.z()))};
  }
  Eigen::Vector3d center(const Eigen::Vector3i& key) const {
    return origin_m + (key.cast<double>().array() + 0.5).matrix() * voxel_m;
  }
  Eigen::Vector3d max_corner_m() const { return origin_m + dims.cast<double>() * voxel_m; }
  bool operator==(const GridSpec& o) const {
    return origin_m == o.origin_m && voxel_m == o.voxel_m && dims == o.dims;
  }
};

}  // namespace vantage::map
