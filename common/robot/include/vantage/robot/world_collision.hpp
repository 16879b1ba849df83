#pragma once
// Ground-truth collision checks of the arm's link meshes (and the scanner body) against the
// world's triangle meshes, and of the arm against itself. Simulation only: it reads the scene's
// ground truth (the arm simulator checks every motion with it, check_start a scene's start).
// FCL stays inside (pimpl).

#include <memory>
#include <string>
#include <vector>

#include "vantage/geometry/geometry.hpp"
#include "vantage/kinematics/arm_model.hpp"
#include "vantage/kinematics/collision_model.hpp"

namespace vantage::robot {

using kinematics::Joints;

/// One contact: a robot frame against a world body (obstacle >= 0) or another robot frame (self).
struct Contact {
  int frame = 0;           ///< ArmModel frame index (1..6 links, 7 scanner body)
  std::string link;        ///< its name
  int obstacle = -1;       ///< index into the world meshes, -1 for a self-collision
  std::string other;       ///< the world body's name, or the other link's name
};

class WorldCollision {
 public:
  /// `world_meshes` in the world frame; `names` (optional, same length) name them in reports.
  /// The base link (frame 0) never moves and is not checked against the world (it stands on its
  /// support by construction).
  WorldCollision(const kinematics::ArmModel& arm, std::vector<geometry::TriangleMesh> world_meshes,
                 std::vector<std::string> names = {}, bool check_self = true);
  WorldCollision(WorldCollision&&) noexcept;
  WorldCollision& operator=(WorldCollision&&) noexcept;
  ~WorldCollision();

  /// All contacts at configuration q (true joints); empty when free.
  std::vector<Contact> contacts(const Joints& q) const;
  /// True at the first contact (faster than contacts()).
  bool in_collision(const Joints& q) const;
  /// Links wholly inside a world body at q, which contacts() cannot see (meshes are surfaces): a
  /// link whose centre lies inside a body by ray parity in three directions (closed bodies; an open
  /// mesh, which some ray leaves through a hole, never counts).
  std::vector<Contact> enclosed(const Joints& q) const;
  /// Upper bound on any link point's travel from qa to qb (the arm's displacement bound).
  double max_displacement_m(const Joints& qa, const Joints& qb) const;
  std::size_t world_size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::robot
