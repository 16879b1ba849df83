#include "vantage/robot/world_collision.hpp"

#include <fcl/narrowphase/collision.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "vantage/kinematics/fcl_mesh.hpp"

namespace vantage::robot {

using geometry::Pose;
using Bvh = kinematics::FclMesh;

struct WorldCollision::Impl {
  kinematics::ArmModel arm;
  kinematics::RobotCollisionModel robot;
  bool check_self = true;
  std::vector<std::shared_ptr<Bvh>> world;
  std::vector<geometry::TriangleMesh> world_mesh;  // for enclosed(): FCL's meshes are surfaces
  std::vector<Eigen::AlignedBox3d> world_box;
  std::vector<std::string> names;
  std::array<std::shared_ptr<Bvh>, kinematics::ArmModel::kNumFrames> link;
  std::array<Eigen::Vector3d, kinematics::ArmModel::kNumFrames> link_center;  // bounding sphere, link frame
  std::array<double, kinematics::ArmModel::kNumFrames> link_radius{};

  Impl(const kinematics::ArmModel& a, bool self) : arm(a), robot(a), check_self(self) {}

  // Robot frame f at pose T against world mesh w.
  bool collide(int f, const Pose& T, std::size_t w) const {
    const auto fi = static_cast<std::size_t>(f);
    const Eigen::Vector3d c = T * link_center[fi];
    // Sphere vs box prefilter.
    if (world_box[w].exteriorDistance(c) > link_radius[fi]) return false;
    fcl::CollisionRequestd req;
    fcl::CollisionResultd res;
    fcl::collide(link[fi].get(), fcl::Transform3d(T.matrix()), world[w].get(), fcl::Transform3d::Identity(), req, res);
    return res.isCollision();
  }

  template <typename OnContact>
  void scan(const Joints& q, OnContact&& on_contact) const {
    kinematics::ArmModel::FramePoses T;
    arm.link_poses(q, T);
    for (int f = 1; f < kinematics::ArmModel::kNumFrames; ++f) {
      if (!link[static_cast<std::size_t>(f)]) continue;
      for (std::size_t w = 0; w < world.size(); ++w) {
        if (collide(f, T[static_cast<std::size_t>(f)], w) && !on_contact(f, static_cast<int>(w))) return;
      }
    }
  }
};

WorldCollision::WorldCollision(const kinematics::ArmModel& arm, std::vector<geometry::TriangleMesh> meshes,
                               std::vector<std::string> names, bool check_self)
    : impl_(std::make_unique<Impl>(arm, check_self)) {
  Impl& m = *impl_;
  for (std::size_t w = 0; w < meshes.size(); ++w) {
    if (meshes[w].empty()) continue;
    m.world.push_back(kinematics::make_fcl_mesh(meshes[w]));
    m.world_mesh.push_back(meshes[w]);
    const Eigen::AlignedBox3f b = meshes[w].bounds();
    m.world_box.emplace_back(b.min().cast<double>(), b.max().cast<double>());
    m.names.push_back(w < names.size() ? names[w] : "obstacle " + std::to_string(w));
  }
  for (int f = 0; f < kinematics::ArmModel::kNumFrames; ++f) {
    const auto& mesh = arm.shape(f).mesh;
    if (mesh.empty()) continue;
    const auto fi = static_cast<std::size_t>(f);
    m.link[fi] = kinematics::make_fcl_mesh(mesh);
    m.link_center[fi] = mesh.bounds().center().cast<double>();
    double r = 0.0;
    for (const auto& v : mesh.vertices) r = std::max(r, (v.cast<double>() - m.link_center[fi]).norm());
    m.link_radius[fi] = r + 1e-6;
  }
}

WorldCollision::WorldCollision(WorldCollision&&) noexcept = default;
WorldCollision& WorldCollision::operator=(WorldCollision&&) noexcept = default;
WorldCollision::~WorldCollision() = default;

std::vector<Contact> WorldCollision::contacts(const Joints& q) const {
  std::vector<Contact> out;
  const auto& frames = impl_->arm.frame_names();
  impl_->scan(q, [&](int f, int w) {
    out.push_back(Contact{f, frames[static_cast<std::size_t>(f)], w, impl_->names[static_cast<std::size_t>(w)]});
    return true;
  });
  if (impl_->check_self) {
    for (const auto& p : impl_->robot.self_collision_pairs(q)) {
      out.push_back(Contact{p.a, frames[static_cast<std::size_t>(p.a)], -1, frames[static_cast<std::size_t>(p.b)]});
    }
  }
  return out;
}

bool WorldCollision::in_collision(const Joints& q) const {
  bool hit = false;
  impl_->scan(q, [&](int, int) {
    hit = true;
    return false;
  });
  return hit || (impl_->check_self && impl_->robot.self_collision(q));
}

std::vector<Contact> WorldCollision::enclosed(const Joints& q) const {
  // Directions no face of a primitive or an axis-aligned box is parallel to.
  static const std::array<Eigen::Vector3d, 3> kRays = {Eigen::Vector3d(0.5773, 0.5774, 0.5773).normalized(),
                                                       Eigen::Vector3d(-0.3122, 0.8165, -0.4851).normalized(),
                                                       Eigen::Vector3d(0.7071, -0.2673, 0.6547).normalized()};
  const auto crossings = [](const geometry::TriangleMesh& mesh, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) {
    int n = 0;
    for (const auto& t : mesh.triangles) {  // Moller-Trumbore, forward hits only
      const Eigen::Vector3d a = mesh.vertices[static_cast<std::size_t>(t[0])].cast<double>();
      const Eigen::Vector3d e1 = mesh.vertices[static_cast<std::size_t>(t[1])].cast<double>() - a;
      const Eigen::Vector3d e2 = mesh.vertices[static_cast<std::size_t>(t[2])].cast<double>() - a;
      const Eigen::Vector3d p = dir.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-15) continue;
      const Eigen::Vector3d s = origin - a;
      const double u = s.dot(p) / det;
      if (u < 0.0 || u > 1.0) continue;
      const Eigen::Vector3d qv = s.cross(e1);
      const double v = dir.dot(qv) / det;
      if (v < 0.0 || u + v > 1.0) continue;
      if (e2.dot(qv) / det > 0.0) ++n;
    }
    return n;
  };
  std::vector<Contact> out;
  const auto& frames = impl_->arm.frame_names();
  kinematics::ArmModel::FramePoses T;
  impl_->arm.link_poses(q, T);
  for (int f = 1; f < kinematics::ArmModel::kNumFrames; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    if (!impl_->link[fi]) continue;
    const Eigen::Vector3d c = T[fi] * impl_->link_center[fi];
    for (std::size_t w = 0; w < impl_->world.size(); ++w) {
      if (!impl_->world_box[w].contains(c)) continue;
      const bool inside = std::all_of(kRays.begin(), kRays.end(),
                                      [&](const Eigen::Vector3d& d) { return crossings(impl_->world_mesh[w], c, d) % 2 == 1; });
      if (inside) out.push_back(Contact{f, frames[fi], static_cast<int>(w), impl_->names[w]});
    }
  }
  return out;
}

double WorldCollision::max_displacement_m(const Joints& qa, const Joints& qb) const {
  return impl_->robot.max_displacement_m(qa, qb);
}

std::size_t WorldCollision::world_size() const { return impl_->world.size(); }

}  // namespace vantage::robot
