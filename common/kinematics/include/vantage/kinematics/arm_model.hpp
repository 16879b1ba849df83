#pragma once
// A 6R serial arm with an ortho-parallel basis and a spherical wrist (KUKA KR5 sixx, KR16, the
// paper's powercube arm), plus the range scanner mounted on its flange: URDF loading, joint limits,
// forward kinematics and the closed-form inverse kinematics of Brandstoetter, Angerer and Hofbaur
// (2014) returning every solution (up to 8). Pure computation: thread-safe for const use.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "vantage/core/error.hpp"
#include "vantage/core/joints.hpp"
#include "vantage/geometry/geometry.hpp"

namespace vantage::kinematics {

using vantage::Joints;  // the one joint vector (vantage/core/joints.hpp)
using vantage::kNumJoints;

struct JointLimits {
  Joints lower_rad = Joints::Constant(-3.0);
  Joints upper_rad = Joints::Constant(3.0);
  Joints max_velocity_rad_s = Joints::Constant(1.0);
};

/// The seven parameters of Brandstoetter et al. (2014), Fig. 2, in metres, and the map from the
/// arm's joint angles q (URDF convention) to the paper's angles: theta_i = sign_i * q_i + offset_i.
/// The paper's base frame B (z along axis 1, axis 2 along y at theta = 0, arm up along z) sits at
/// T_base_B in the arm's base link; the paper's end frame E (at the wrist centre + c4 along
/// axis 6) relates to the flange (the last URDF link) by the constant T_E_flange.
struct OrthoParallelParams {
  double a1 = 0.0;  ///< shoulder offset: axis 1 to axis 2, along x_B [m]
  double a2 = 0.0;  ///< elbow offset: perpendicular to the forearm (along x at theta = 0) [m]
  double b = 0.0;   ///< lateral offset of the wrist centre from axis 1, along y_B [m]
  double c1 = 0.0;  ///< height of axis 2 above the origin of B [m]
  double c2 = 0.0;  ///< upper arm: axis 2 to axis 3 [m]
  double c3 = 0.0;  ///< forearm: axis 3 to the wrist centre, along axis 4 [m]
  double c4 = 0.0;  ///< wrist centre to the origin of E, along axis 6 [m]
  Joints offset_rad = Joints::Zero();       ///< theta_i = sign_i * q_i + offset_i
  std::array<int, 6> sign = {1, 1, 1, 1, 1, 1};  ///< +1 or -1 per joint
  geometry::Pose T_base_B = geometry::Pose::Identity();      ///< paper base frame in the base link
  geometry::Pose T_E_flange = geometry::Pose::Identity();    ///< flange in the paper end frame
};

/// How the parameters of an arm loaded from a URDF were derived and checked.
struct DerivationReport {
  double max_position_error_m = 0.0;  ///< URDF chain vs. ortho-parallel model, random q
  double max_rotation_error_rad = 0.0;
  int samples = 0;
};

/// What is singular about a pose (bit flags, see IkSolutions::singular).
enum IkSingularity : std::uint8_t {
  kNoSingularity = 0,
  kWristSingular = 1,     ///< theta5 = 0: only theta4 + theta6 is determined (theta4 is taken from the seed, or 0)
  kElbowSingular = 2,     ///< arm stretched/folded: the two elbow branches coincide
  kShoulderSingular = 4,  ///< wrist centre on axis 1 (b = 0): theta1 is free (taken from the seed, or 0)
};

enum class IkStatus : std::uint8_t {
  kOk = 0,            ///< at least one solution within the joint limits
  kUnreachable = 1,   ///< the wrist centre is out of reach for every branch
  kOutOfLimits = 2,   ///< reachable, but every branch violates the joint limits
  kInvalidPose = 3,   ///< non-finite or non-rigid input pose
};
std::string_view to_string(IkStatus status);

struct IkSolution {
  Joints q = Joints::Zero();
  /// Branch index 0..7 = shoulder (bit 2: 0 front, 1 back) | elbow (bit 1) | wrist flip (bit 0).
  std::uint8_t branch = 0;
};

/// Up to 8 solutions, no heap allocation: iterate with range-for.
struct IkSolutions {
  IkStatus status = IkStatus::kUnreachable;
  std::uint8_t singular = kNoSingularity;  ///< IkSingularity flags of the pose
  std::uint8_t reachable_branches = 0;     ///< branches that reach the pose before limit filtering
  std::size_t count = 0;
  std::array<IkSolution, 8> solutions{};

  bool ok() const { return status == IkStatus::kOk; }
  bool empty() const { return count == 0; }
  std::size_t size() const { return count; }
  const IkSolution& operator[](std::size_t i) const { return solutions[i]; }
  const IkSolution* begin() const { return solutions.data(); }
  const IkSolution* end() const { return solutions.data() + count; }
};

/// Link geometry as the URDF (or the built-in model) gives it, in the link's own frame.
struct LinkShape {
  geometry::TriangleMesh mesh;  ///< collision geometry as triangles (primitives are tessellated conservatively)
};

/// The range scanner's body and mount. Sensor frame: z = viewing axis, x right, y down.
struct SensorMount {
  geometry::Pose T_flange_sensor = geometry::Pose::Identity();
  Eigen::Vector3d body_half_extents_m{0.025, 0.03, 0.04};  ///< box in the sensor frame
  Eigen::Vector3d body_center_sensor_m{0.0, 0.0, -0.04};   ///< box centre in the sensor frame
};

struct UrdfOptions {
  /// Drop fixed joints above the first revolute joint (e.g. the KR5's y-up arm_to_world_fixed):
  /// the scene gives the base pose in its z-up world instead.
  bool drop_root_fixed_joints = true;
  /// Parameters given in config instead of derived from the URDF (still verified against the chain).
  std::optional<OrthoParallelParams> params;
};

class ArmModel {
 public:
  /// Number of poses link_poses() returns: base link, links 1..6 (6 = flange), sensor.
  static constexpr int kNumFrames = 8;
  static constexpr int kSensorFrame = 7;

  /// Loads a URDF whose chain holds exactly 6 revolute joints (fixed joints allowed). Mesh file
  /// names are resolved relative to the URDF's folder. Throws ConfigError (naming the file and the
  /// problem) when the file is missing, malformed or not an ortho-parallel arm with spherical wrist.
  static ArmModel from_urdf(const std::filesystem::path& urdf_file, const geometry::Pose& T_world_base,
                            std::optional<SensorMount> mount = std::nullopt, const UrdfOptions& options = {});
  static ArmModel from_urdf_string(std::string_view urdf_xml, const std::filesystem::path& mesh_root,
                                   const geometry::Pose& T_world_base, std::optional<SensorMount> mount = std::nullopt,
                                   const UrdfOptions& options = {}, std::string_view source_name = "<string>");
  /// A built-in arm by name: "large_6r" (KR16-like, ~1.6 m reach, box/cylinder links) or
  /// "kuka_kr5_sixx_r650" (the KR5 from config/robots, needs VANTAGE_SOURCE_DIR or an install). Throws ConfigError.
  static ArmModel builtin(std::string_view name, const geometry::Pose& T_world_base,
                          std::optional<SensorMount> mount = std::nullopt);
  static std::vector<std::string> builtin_names();

  /// The default mount: scanner origin 8 cm beyond the flange on axis 6, looking along the
  /// approach axis (axis 6 pointing away from the wrist centre); the body is a 5 x 6 cm box from
  /// just beyond the flange link's geometry to the sensor origin.
  SensorMount default_mount() const;

  const std::string& name() const;
  const JointLimits& limits() const;
  /// Replaces the limits (e.g. a scene narrowing them). Throws ConfigError when lower >= upper or a velocity <= 0.
  void set_limits(const JointLimits& limits);
  bool within_limits(const Joints& q, double tolerance_rad = 1e-9) const;
  const OrthoParallelParams& params() const;
  const DerivationReport& derivation() const;
  const geometry::Pose& T_world_base() const;
  void set_T_world_base(const geometry::Pose& T_world_base);
  const SensorMount& mount() const;
  void set_mount(const SensorMount& mount);
  /// Link names in link_poses() order (base, 6 links, "sensor").
  const std::vector<std::string>& frame_names() const;
  const std::array<std::string, 6>& joint_names() const;
  /// Collision geometry of frame i (0..6) in that link's frame; the sensor body is frame 7.
  const LinkShape& shape(int frame) const;
  /// Joint i's origin (a point on its axis) and unit axis in the frame of its parent link (i-1).
  const geometry::Pose& T_parent_joint(int joint) const;
  const Eigen::Vector3d& joint_axis(int joint) const;
  /// A configuration that is collision-free for the arm alone (zero, or the URDF's safe pose).
  const Joints& home() const;

  /// T_world_sensor of the configuration (no limit check).
  geometry::Pose forward(const Joints& q) const;
  /// T_world_flange of the configuration.
  geometry::Pose forward_flange(const Joints& q) const;
  /// World poses of the base link, links 1..6 and the sensor (kNumFrames entries); `out` is resized.
  void link_poses(const Joints& q, std::vector<geometry::Pose>& T_world_link) const;
  using FramePoses = std::array<geometry::Pose, kNumFrames>;
  void link_poses(const Joints& q, FramePoses& T_world_link) const;  ///< allocation-free

  /// All inverse kinematics solutions of T_world_sensor within the joint limits, one per branch.
  /// Joints whose range exceeds 2*pi have several representatives per branch: the one nearest to
  /// `seed` is returned (without a seed: nearest to the middle of the joint range). Wrist and
  /// shoulder singularities take the free angle from the seed (or 0).
  IkSolutions inverse(const geometry::Pose& T_world_sensor, const Joints* seed = nullptr) const;
  /// Same for a flange pose.
  IkSolutions inverse_flange(const geometry::Pose& T_world_flange, const Joints* seed = nullptr) const;
  /// Every configuration within limits equal to q modulo 2*pi per joint (q itself first when within limits).
  std::vector<Joints> equivalent_configurations(const Joints& q) const;

  ArmModel(const ArmModel&);
  ArmModel(ArmModel&&) noexcept;
  ArmModel& operator=(const ArmModel&);
  ArmModel& operator=(ArmModel&&) noexcept;
  ~ArmModel();

  struct Impl;

 private:
  explicit ArmModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The paper's forward kinematics in its own frames (B to E), for the given theta (paper angles).
geometry::Pose ortho_parallel_forward(const OrthoParallelParams& p, const Joints& theta);

/// Smallest absolute difference of two angles, in [0, pi].
double angle_distance(double a_rad, double b_rad);

}  // namespace vantage::kinematics
