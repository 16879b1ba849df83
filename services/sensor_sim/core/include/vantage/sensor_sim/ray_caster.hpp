#pragma once
// Ray casting against the ground-truth scene: static world meshes (object, obstacles, support)
// plus dynamic meshes placed at a pose per cast (the arm's links), so a scan can see the robot.
// Embree 3 does the work; it stays behind a pimpl so no Embree header leaks to users.

#include <cstdint>
#include <memory>
#include <span>

#include <Eigen/Core>

#include "vantage/core/error.hpp"
#include "vantage/geometry/geometry.hpp"

namespace vantage::sensor_sim {

/// Identifies a mesh added to a RayCaster (static or dynamic); ids are dense from 0.
using MeshId = int;

/// A dynamic mesh and where it is for the next casts.
struct DynamicPose {
  MeshId id = -1;
  geometry::Pose T_world_mesh = geometry::Pose::Identity();
};

/// Result of one ray.
struct RayHit {
  float distance_m = 0.0f;    ///< along the unit ray; meaningful only when `mesh >= 0`
  float cos_incidence = 0.0f; ///< |cos| of the angle between the ray and the surface normal
  MeshId mesh = -1;           ///< the mesh hit, -1 when nothing was hit within the range
};

class RayCaster {
 public:
  RayCaster();
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// A mesh fixed in the world (vertices in the world frame). Empty meshes are accepted and
  /// never hit. Rejects non-finite vertices or out-of-range indices.
  Expected<MeshId> add_static(const geometry::TriangleMesh& mesh_world);
  /// A mesh in its own frame, placed by set_poses(); hidden until it is given a pose.
  Expected<MeshId> add_dynamic(const geometry::TriangleMesh& mesh_local);

  /// Places the listed dynamic meshes; dynamic meshes not listed are hidden. Rejects unknown or
  /// static ids and non-rigid or non-finite poses (then nothing changes).
  Expected<void> set_poses(std::span<const DynamicPose> poses);

  /// The nearest hit along `direction` (unit) from `origin` within [t_min, t_max].
  RayHit cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_min,
              float t_max) const;
  /// Casts many rays from one origin: out[i] for directions[i]. Sizes must match.
  void cast(const Eigen::Vector3f& origin, std::span<const Eigen::Vector3f> directions, float t_min,
            float t_max, std::span<RayHit> out) const;
  /// True when the open segment from `a` to `b` (shortened by `margin_m` at both ends) hits
  /// nothing: the line-of-sight test of the evaluator.
  bool segment_clear(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float margin_m) const;
  /// Number of surface crossings along the ray (all hits, not just the nearest), for
  /// inside/outside tests of closed meshes.
  int count_crossings(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction,
                      float t_max) const;

  int mesh_count() const;
  bool is_dynamic(MeshId id) const;
  std::size_t triangle_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::sensor_sim
