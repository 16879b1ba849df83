#pragma once
// The arm's link geometry for collision checking: a padded sphere cover of every link (fast map
// queries for the planners), exact mesh self-collision (FCL, hidden behind pimpl), and a true upper
// bound on link travel between two configurations (to choose edge-check resolution).

#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "vantage/geometry/geometry.hpp"
#include "vantage/kinematics/arm_model.hpp"

namespace vantage::kinematics {

/// A sphere in the world frame. vantage::map takes the same type (map::Sphere aliases it).
struct Sphere {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};

/// Padding of the robot's sphere cover when a scan's returns on the robot itself are dropped
/// (mapping's self-filter, registration's robot filter: both must drop the same returns).
inline constexpr double kSelfFilterPaddingM = 0.02;

struct SphereModelSettings {
  double padding_m = 0.01;            ///< added to every radius beyond the exact cover of the mesh
  double max_sphere_radius_m = 0.08;  ///< links are split along their long axis until spheres are this small (approx.)
  int max_spheres_per_link = 12;
  double sample_spacing_m = 0.005;    ///< surface sampling for the cover; the radius includes this bound
  bool include_base = false;          ///< the base link never moves: planners usually leave it out
  /// Self-collision: for costly near-contact pairs (e.g. the KR5's forearm and palm) precompute the
  /// mesh distance over a 2-degree grid of the one joint their relative pose depends on; a distance
  /// above the lever-arm bound proves the pair apart without FCL (exact, only faster).
  bool self_collision_tables = true;
};

/// One sphere of the cover, in its link's frame.
struct LinkSphere {
  int frame = 0;  ///< ArmModel frame index (0 base .. 6 flange, 7 sensor)
  Eigen::Vector3d center_link_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};

/// A pair of frames in contact.
struct FramePair {
  int a = 0;
  int b = 0;
};

class RobotCollisionModel {
 public:
  /// Builds the FCL models and the sphere cover from `arm`'s link shapes (kept by value: the model
  /// stays valid if `arm` goes away; call rebuild() after changing the arm's mount).
  explicit RobotCollisionModel(const ArmModel& arm, const SphereModelSettings& settings = {});
  RobotCollisionModel(RobotCollisionModel&&) noexcept;
  RobotCollisionModel& operator=(RobotCollisionModel&&) noexcept;
  ~RobotCollisionModel();

  const ArmModel& arm() const;
  const SphereModelSettings& settings() const;

  /// The padded sphere cover in the world frame at configuration q (`out` is resized, same order
  /// as link_spheres()). Every point of every link mesh (and the sensor body) lies inside some sphere
  /// shrunk by padding_m.
  void spheres(const Joints& q, std::vector<Sphere>& out_world) const;
  std::span<const LinkSphere> link_spheres() const;
  /// The padded spheres of the frames that move with joint 1 alone (frame 1, the column turning on
  /// the base) over joint 1's whole range, the other joints as in q: the robot's own base
  /// interference contour, which must be clear of obstacles for the arm to turn at all. Samples
  /// joint 1 so that no sphere centre moves more than `step_m` between samples.
  std::vector<Sphere> base_sweep(const Joints& q, double step_m) const;

  /// True when two non-adjacent frames intersect (pairs in contact in the home configuration are
  /// permanently allowed: they touch by construction, see allowed_pairs()).
  /// With `margin_m` > 0, also when two of them come closer than that (FCL distance): a planned
  /// configuration must stay clear by what the arm's calibration error can move its links.
  bool self_collision(const Joints& q, double margin_m = 0.0) const;
  /// The colliding frame pairs at q (empty when free).
  std::vector<FramePair> self_collision_pairs(const Joints& q) const;
  /// Frame pairs checked by self_collision, and those excluded (adjacent or touching at home).
  const std::vector<FramePair>& checked_pairs() const;
  const std::vector<FramePair>& allowed_pairs() const;

  /// Upper bound on the distance any point of any link (and the sensor body) travels along the
  /// straight joint-space segment qa -> qb: sum_i |qb_i - qa_i| * R_i, where R_i bounds the distance
  /// of all geometry downstream of joint i from joint i's axis in every configuration.
  double max_displacement_m(const Joints& qa, const Joints& qb) const;
  /// The per-joint lever arms R_i [m].
  const Joints& lever_arms_m() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::kinematics
