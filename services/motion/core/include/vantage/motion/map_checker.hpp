#pragma once
// The WorkspaceChecker over the three-state map replica and the robot's padded sphere cover:
// unknown counts as unsafe, outside the grid is unknown, motions are sampled so that no link
// point travels more than step_m between checked configurations (max_displacement_m bound).
// Also turns a map delta into the bricks it changes, for Roadmap::update.

#include <vector>

#include "vantage/kinematics/collision_model.hpp"
#include "vantage/map/map_delta.hpp"
#include "vantage/map/occupancy_map.hpp"
#include "vantage/motion/roadmap.hpp"
#include "vantage/motion/workspace_checker.hpp"

namespace vantage::motion {

struct MapCheckerSettings {
  double step_m = 0.0;  ///< max link travel between checked configurations of a motion, m; <= 0: the voxel size
};

/// Not thread-safe (scratch buffers): one planner thread uses it.
class MapChecker final : public WorkspaceChecker {
 public:
  /// `map` and `robot` must outlive the checker.
  MapChecker(const map::OccupancyMap& map, const kinematics::RobotCollisionModel& robot,
             MapCheckerSettings settings = {});

  CheckResult check_config(const Joints& q, std::vector<BrickId>* touched) const override;
  CheckResult check_motion(const Joints& a, const Joints& b, std::vector<BrickId>* touched) const override;
  bool config_touches(const Joints& q, std::span<const Eigen::Vector3f> voxels) const override;
  bool motion_touches(const Joints& a, const Joints& b, std::span<const Eigen::Vector3f> voxels) const override;
  bool self_collision(const Joints& q) const override;
  bool motion_self_collision(const Joints& a, const Joints& b) const override;
  std::size_t brick_count() const override { return brick_count_; }

  /// The bricks `delta` changes, and those where a free voxel stops being free. Call it BEFORE
  /// applying the delta to the map (it reads the old states).
  BrickChange summarize(const map::MapDelta& delta) const;
  /// Refreshes the checker's per-brick voxel masks AFTER the delta was applied to the map (then
  /// hand the change to Roadmap::update). refresh_all() after loading a snapshot.
  void refresh(const BrickChange& change);
  void refresh_all();

  const map::OccupancyMap& map() const { return map_; }
  const kinematics::RobotCollisionModel& robot() const { return robot_; }
  double step_m() const { return step_m_; }
  /// Number of checked motion samples for a -> b (>= 2: both ends).
  int motion_samples(const Joints& a, const Joints& b) const;
  /// Counters since construction (benchmarks).
  std::size_t configs_checked() const { return configs_checked_; }

 private:
  BrickId brick_of(const Eigen::Vector3i& key) const;
  // Map status of the robot at q; adds bricks to `touched` per the WorkspaceChecker contract.
  CheckResult check_spheres(const Joints& q, std::vector<BrickId>* touched) const;
  void add_overlapped(const map::Sphere& s, std::vector<BrickId>& out) const;

  // Per brick, bit (x + 8 y) of word z: non-free voxels, occupied voxels (outside the grid counts
  // as unknown). The robot's spheres are tested row by row against them: a wholly free brick
  // costs one test, a mixed one a few dozen word operations instead of 512 voxel reads.
  struct BrickMask {
    std::uint64_t nonfree[8];
    std::uint64_t occupied[8];
  };
  void refresh_brick(BrickId b);
  // Map status of one sphere; on unknown, the blocker voxel's brick and centre.
  Status sphere_status(const map::Sphere& s, BrickId& blocker, Eigen::Vector3f& point) const;

  const map::OccupancyMap& map_;
  std::vector<BrickMask> masks_;
  std::vector<std::uint8_t> any_nonfree_;
  const kinematics::RobotCollisionModel& robot_;
  double step_m_;
  Eigen::Vector3i brick_dims_;
  std::size_t brick_count_;
  mutable std::vector<kinematics::Sphere> robot_spheres_;
  mutable std::vector<map::Sphere> spheres_;
  mutable std::vector<std::uint32_t> mark_;  // per brick: stamp of the last touched-set it joined
  mutable std::uint32_t stamp_ = 0;
  mutable std::size_t configs_checked_ = 0;
};

}  // namespace vantage::motion
