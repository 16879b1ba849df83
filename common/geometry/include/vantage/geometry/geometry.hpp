#pragma once
// Rigid transforms and triangle meshes shared by every library. Transforms are named by their
// frames: T_world_sensor maps a point in the sensor frame to the world frame.

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

namespace vantage::geometry {

using Pose = Eigen::Isometry3d;

/// True when every coefficient is finite and the rotation block is orthonormal to `tolerance`.
bool is_finite(const Pose& pose);
bool is_rigid(const Pose& pose, double tolerance = 1e-6);

/// URDF convention: R = Rz(yaw) * Ry(pitch) * Rx(roll).
Pose from_xyz_rpy(const Eigen::Vector3d& xyz_m, const Eigen::Vector3d& rpy_rad);
Eigen::Vector3d rpy(const Eigen::Matrix3d& rotation);

/// A pose at `position_m` whose z axis is `z_axis` (normalised here), rotated by `roll_rad` about
/// that axis. Roll 0 puts x as close as possible to the world's horizontal plane (x = z_axis x up),
/// falling back to the world x axis when looking straight up or down.
Pose look_along(const Eigen::Vector3d& position_m, const Eigen::Vector3d& z_axis, double roll_rad = 0.0);

/// Angle in radians of the relative rotation a^-1 * b.
double rotation_angle(const Pose& a, const Pose& b);
/// Distance in metres between the origins of a and b.
double translation_distance(const Pose& a, const Pose& b);

/// Where the ray origin + t * dir (dir unit) enters the sphere, t >= 0 in the units given; none when
/// it misses, leaves away from it, or starts inside it (a body that holds the ray's origin, e.g. the
/// sensor's own housing, hides nothing).
inline std::optional<double> ray_sphere_entry(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                              const Eigen::Vector3d& center, double radius) {
  const Eigen::Vector3d oc = center - origin;
  const double along = oc.dot(dir), r2 = radius * radius, c2 = oc.squaredNorm();
  if (c2 <= r2 || along <= 0.0) return std::nullopt;
  const double d2 = c2 - along * along;  // squared distance of the centre from the ray's line
  if (d2 > r2) return std::nullopt;
  return along - std::sqrt(r2 - d2);
}

/// Indexed triangle mesh in the frame its owner says (usually the world frame).
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;

  std::size_t size() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }
  /// The mesh with every vertex mapped by `T`.
  TriangleMesh transformed(const Pose& T) const;
  /// Appends `other`'s triangles, re-indexed.
  void append(const TriangleMesh& other);
  double area() const;
  Eigen::AlignedBox3f bounds() const;
};

}  // namespace vantage::geometry
