#pragma once
// The seam between the sensor-based roadmap and the world it plans in: classifies robot
// configurations and straight joint-space motions as free / unknown / occupied and says which
// map bricks the answer depends on, so that a map delta re-checks only what it can change.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "vantage/kinematics/arm_model.hpp"

namespace vantage::motion {

using kinematics::Joints;  // the one joint vector

/// Brick: a cube of voxels (8^3 by default) used to index what depends on which part of the map.
using BrickId = std::uint32_t;
inline constexpr BrickId kNoBrick = std::numeric_limits<BrickId>::max();

enum class Status : std::uint8_t {
  kFree,      ///< every voxel the robot's padded spheres touch is known free; no self-collision
  kUnknown,   ///< touches unknown space (or leaves the workspace), nothing occupied found
  kOccupied,  ///< touches an occupied voxel (or the robot collides with itself)
};

struct CheckResult {
  Status status = Status::kUnknown;
  Eigen::Vector3f blocker_point_m{0, 0, 0};    ///< world centre of that voxel (exploration gain)
};

/// Must be thread-compatible (const calls from one thread at a time) unless concurrent() says
/// more. Implementations: the map checker (OccupancyMap + RobotCollisionModel) and simple fakes
/// in tests.
class WorkspaceChecker {
 public:
  virtual ~WorkspaceChecker() = default;

  /// Map status of one configuration (self-collision is asked separately: it never changes).
  /// When `touched` is given it receives the bricks the answer depends on (unsorted, may repeat):
  /// for free, every brick the robot's spheres overlap (a voxel there turning non-free can change
  /// it); for unknown, the bricks holding the unknown voxels found (only a change there can free
  /// it); nothing for occupied (occupied samples are dropped).
  virtual CheckResult check_config(const Joints& q, std::vector<BrickId>* touched) const = 0;

  /// Map status of the straight joint-space motion a -> b, endpoints included, sampled so that
  /// no link point moves more than the check step between samples. Stops at the first
  /// non-free sample. `touched` as for check_config.
  virtual CheckResult check_motion(const Joints& a, const Joints& b, std::vector<BrickId>* touched) const = 0;

  /// check_motion for a roadmap edge whose ends are known free in the current map (nodes): the
  /// ends may be skipped, and `touched` need not hold their bricks (the nodes watch those; a node
  /// that stops being free deactivates its edges). `hint` (in/out, may be null): the sample index
  /// where the previous check of this motion stopped (-1: none), tried first.
  virtual CheckResult check_edge(const Joints& a, const Joints& b, std::vector<BrickId>* touched, int* /*hint*/) const {
    return check_motion(a, b, touched);
  }

  /// Self-collision of one configuration and along a -> b (same sampling as check_motion).
  virtual bool self_collision(const Joints& q) const = 0;
  virtual bool motion_self_collision(const Joints& a, const Joints& b) const = 0;

  /// Whether the robot's volume at q (or swept along a -> b) touches any of the voxels with the
  /// given centres: the cheap test of a free item against voxels that stopped being free. The
  /// default says yes (the item is then fully re-checked).
  virtual bool config_touches(const Joints& /*q*/, std::span<const Eigen::Vector3f> /*voxels*/) const { return true; }
  virtual bool motion_touches(const Joints& /*a*/, const Joints& /*b*/, std::span<const Eigen::Vector3f> /*voxels*/) const {
    return true;
  }

  /// True when const calls may run on several threads at once, and self_collision /
  /// motion_self_collision also while the map changes (they never read it). The roadmap then
  /// checks edges' self-collision in the background and re-checks on both cores.
  virtual bool concurrent() const { return false; }

  /// Number of bricks (ids are 0 .. brick_count()-1).
  virtual std::size_t brick_count() const = 0;
};

}  // namespace vantage::motion
