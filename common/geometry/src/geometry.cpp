#include "vantage/geometry/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace vantage::geometry {

bool is_finite(const Pose& pose) { return pose.matrix().allFinite(); }

bool is_rigid(const Pose& pose, double tolerance) {
  if (!is_finite(pose)) return false;
  const Eigen::Matrix3d R = pose.linear();
  return (R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < tolerance &&
         std::abs(R.determinant() - 1.0) < tolerance;
}

Pose from_xyz_rpy(const Eigen::Vector3d& xyz_m, const Eigen::Vector3d& rpy_rad) {
  Pose pose = Pose::Identity();
  pose.translation() = xyz_m;
  pose.linear() = (Eigen::AngleAxisd(rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(rpy_rad.y(), Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(rpy_rad.x(), Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  return pose;
}

Eigen::Vector3d rpy(const Eigen::Matrix3d& R) {
  // Inverse of Rz(yaw) Ry(pitch) Rx(roll); pitch is clamped into [-pi/2, pi/2].
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  if (std::abs(R(2, 0)) > 1.0 - 1e-12) {  // gimbal lock: put all of the z rotation into yaw
    return {0.0, pitch, std::atan2(-R(0, 1), R(1, 1))};
  }
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

Pose look_along(const Eigen::Vector3d& position_m, const Eigen::Vector3d& z_axis, double roll_rad) {
  const Eigen::Vector3d z = z_axis.normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX() - z * z.x();  // looking straight up or down
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  Pose pose = Pose::Identity();
  pose.translation() = position_m;
  pose.linear() = R * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

double rotation_angle(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

double translation_distance(const Pose& a, const Pose& b) {
  return (a.translation() - b.translation()).norm();
}

TriangleMesh TriangleMesh::transformed(const Pose& T) const {
  TriangleMesh out = *this;
  const Eigen::Isometry3f Tf = T.cast<float>();
  for (auto& v : out.vertices) v = Tf * v;
  return out;
}

void TriangleMesh::append(const TriangleMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const auto& t : other.triangles) triangles.push_back(t + Eigen::Vector3i::Constant(offset));
}

double TriangleMesh::area() const {
  double sum = 0.0;
  for (const auto& t : triangles) {
    const Eigen::Vector3f e1 = vertices[t[1]] - vertices[t[0]];
    const Eigen::Vector3f e2 = vertices[t[2]] - vertices[t[0]];
    sum += 0.5 * static_cast<double>(e1.cross(e2).norm());
  }
  return sum;
}

Eigen::AlignedBox3f TriangleMesh::bounds() const {
  Eigen::AlignedBox3f box;
  for (const auto& v : vertices) box.extend(v);
  return box;
}

}  // namespace vantage::geometry
